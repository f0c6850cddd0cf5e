#include "ecotraj/ocp/dataset/read_text.h"

#include <fstream>
#include <sstream>

#include "ecotraj/ocp/dataset/dataset_error.h"

namespace ecotraj::ocp {

std::string ReadText(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError("cannot open " + what + " '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace ecotraj::ocp
