#include "ecotraj/ocp/dataset/identity.h"

#include <sstream>

#include "ecotraj/dynamics/base/format.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/ocp/dataset/read_text.h"

namespace ecotraj::ocp {

bool DatasetIdentity::operator==(const DatasetIdentity& other) const {
  return config_hash == other.config_hash && urdf_hash == other.urdf_hash &&
         actuators_hash == other.actuators_hash && tasks == other.tasks &&
         tasks_hash == other.tasks_hash;
}

DatasetIdentity IdentityOf(const DatasetConfig& config, const dynamics::Robot& robot,
                           const GridExpansion& tasks) {
  DatasetIdentity id;
  id.config_hash = HashBytes(config.text);
  id.urdf_hash = robot.urdf_path.empty() ? "" : HashBytes(ReadText(robot.urdf_path, "URDF"));
  id.actuators_hash =
      robot.actuator_path.empty() ? "" : HashBytes(ReadText(robot.actuator_path, "actuator file"));
  id.tasks = static_cast<int>(tasks.tasks.size());
  // tf at the stream's default precision (6 digits), as existing datasets were hashed: another
  // text would make every existing dataset directory look like another dataset's.
  std::ostringstream all;
  for (const GridTask& t : tasks.tasks) {
    all << t.index << ":" << t.task.tf;
    for (int i = 0; i < t.task.q0.size(); ++i)
      all << "," << FormatExact(t.task.q0(i)) << "," << FormatExact(t.task.qf(i));
    all << ";";
  }
  id.tasks_hash = HashBytes(all.str());
  return id;
}

}  // namespace ecotraj::ocp
