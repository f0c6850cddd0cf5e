// The MPI task farm. Messages of generation `phase` (one per GenerateDatasetOnRanks call):
//   worker -> 0, tag kRequest:  'Q'                 the first request of a worker thread
//                               'R' entry \n rows   a finished task (the partial store's JSON
//                                                   entry and rows), and a request for the next
//                               'F' why             that rank cannot go on (its last message):
//                                                   "failed on task 7: ..." or "has another
//                                                   dataset than rank 0 ..."
//   0 -> worker, tag kAssign:   int                 the next task index, or -1: no more
// Around the farm, broadcasts from rank 0: whether tasks are to be served (the directory is
// usable and not already complete), then its dataset identity (identity.h), which every rank
// checks against its own (ranks started with other files or options would solve other tasks
// under the same indices: such a rank fails instead), and at the end whether the generation
// succeeded. Every
// worker thread sends until it is told -1, so rank 0 serves until it has told each of them.
// Only rank 0's main thread calls MPI there (its solver threads do not); on the other ranks the
// solver threads call it one at a time (MPI_THREAD_SERIALIZED).
#include "ecotraj/ocp/dataset/mpi/mpi_generate.h"

#include <mpi.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ecotraj/dynamics/base/parallel_for.h"
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/meta_json.h"
#include "ecotraj/ocp/min_energy_problem.h"

namespace ecotraj::ocp::mpi {
namespace {

constexpr int kTagBase = 1000;
int RequestTag(int phase) { return kTagBase + 2 * phase; }
int AssignTag(int phase) { return kTagBase + 2 * phase + 1; }

void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw DatasetError(std::string("MPI: ") + what + " failed");
}

std::string Encode(const FinishedTrajectory& f) {
  Json entry = ToJson(f.record);
  entry["ok"] = f.record.ok();
  return "R" + entry.dump() + "\n" + f.rows;
}

FinishedTrajectory Decode(const std::string& message) {
  const size_t newline = message.find('\n');
  if (newline == std::string::npos) throw DatasetError("a result message has no record");
  Json entry = Json::parse(message.begin() + 1, message.begin() + newline);
  const bool ok = entry.at("ok").get<bool>();
  entry.erase("ok");
  FinishedTrajectory f;
  f.record = TrajectoryRecordFromJson(entry);
  if (f.record.ok() != ok) throw DatasetError("a result message contradicts itself");
  f.rows = message.substr(newline + 1);
  return f;
}

void SendText(const std::string& text, int destination, int tag) {
  if (text.size() > static_cast<size_t>(INT_MAX)) {
    throw DatasetError("a result of " + std::to_string(text.size()) +
                       " bytes is too large for one MPI message");
  }
  Check(MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, destination, tag,
                 MPI_COMM_WORLD),
        "MPI_Send");
}

int BroadcastFlag(int flag) {
  Check(MPI_Bcast(&flag, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return flag;
}

// Rank 0's `text` on every rank.
std::string BroadcastText(std::string text) {
  int size = static_cast<int>(text.size());
  Check(MPI_Bcast(&size, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  text.resize(size);
  Check(MPI_Bcast(text.data(), size, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return text;
}

std::string IdentityText(const DatasetConfig& config, const dynamics::Robot& robot,
                         const GridExpansion& tasks) {
  return ToJson(IdentityOf(config, robot, tasks)).dump();
}

// Rank 0's farm: its own threads take tasks from the same counter as the other ranks' requests.
class RootFarm : public TaskFarm {
 public:
  RootFarm(int threads, int phase, std::string identity)
      : threads_(threads), phase_(phase), identity_(std::move(identity)) {}

  bool started() const { return started_; }

  void Run(const std::vector<int>& todo, const std::function<FinishedTrajectory(int)>& solve_here,
           const std::function<void(FinishedTrajectory&&)>& finished) override {
    started_ = true;
    BroadcastFlag(1);
    BroadcastText(identity_);
    int mine = 0, remote_threads = 0;
    Check(MPI_Reduce(&mine, &remote_threads, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD), "MPI_Reduce");
    const int count = static_cast<int>(todo.size());
    std::atomic<int> next{0};
    std::mutex error_mutex;
    std::string error;
    auto fail = [&](const std::string& why) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (error.empty()) error = why;
      next = count;  // nothing more is handed out
    };

    std::vector<std::thread> pool;
    for (int t = 0; t < threads_; ++t) {
      pool.emplace_back([&] {
        for (int k = next++; k < count; k = next++) {
          try {
            finished(solve_here(todo[k]));
          } catch (const std::exception& e) {
            fail("rank 0 failed on task " + std::to_string(todo[k]) + ": " + e.what());
          }
        }
      });
    }

    // Serve the other ranks until each of their threads has been told there is no more.
    std::string message;
    int active = remote_threads;
    while (active > 0) {
      int flag = 0;
      MPI_Status status;
      Check(MPI_Iprobe(MPI_ANY_SOURCE, RequestTag(phase_), MPI_COMM_WORLD, &flag, &status),
            "MPI_Iprobe");
      if (!flag) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
        continue;
      }
      int size = 0;
      Check(MPI_Get_count(&status, MPI_CHAR, &size), "MPI_Get_count");
      message.assign(std::max(size, 1), '\0');
      Check(MPI_Recv(message.data(), size, MPI_CHAR, status.MPI_SOURCE, RequestTag(phase_),
                     MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "MPI_Recv");
      message.resize(size);
      const int source = status.MPI_SOURCE;
      const char kind = message.empty() ? '?' : message[0];
      // The next task goes out first, so that the worker solves while the result is stored.
      const int k = kind == 'R' || kind == 'Q' ? next++ : count;
      const int index = k < count ? todo[k] : -1;
      Check(MPI_Send(&index, 1, MPI_INT, source, AssignTag(phase_), MPI_COMM_WORLD), "MPI_Send");
      if (index < 0) --active;
      if (kind == 'R') {
        try {
          finished(Decode(message));
        } catch (const std::exception& e) {
          fail("the result rank " + std::to_string(source) + " sent cannot be stored: " + e.what());
        }
      } else if (kind == 'F') {
        fail("rank " + std::to_string(source) + " " + message.substr(2));
      } else if (kind != 'Q') {
        fail("rank " + std::to_string(source) + " sent a message of unknown kind");
      }
    }
    for (std::thread& t : pool) t.join();
    if (!error.empty()) throw DatasetError(error);
  }

 private:
  int threads_;
  int phase_;
  std::string identity_;
  bool started_ = false;
};

// A rank other than 0: solves what rank 0 hands out, on `threads` threads. Returns how many
// tasks it solved.
int ServeAsWorker(const DatasetConfig& config, const dynamics::Robot& robot,
                  const GridExpansion& tasks, int threads, int phase) {
  const std::string root_identity = BroadcastText("");
  Check(MPI_Reduce(&threads, nullptr, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD), "MPI_Reduce");
  std::string refusal;
  try {
    if (IdentityText(config, robot, tasks) != root_identity) {
      refusal = "F has another dataset than rank 0 (another config, robot files or grid): " +
                std::string("every rank must be started with the same files and options");
    }
  } catch (const std::exception& e) {
    refusal = std::string("F its dataset cannot be identified: ") + e.what();
  }
  std::unique_ptr<MinEnergyOracle> oracle;
  if (refusal.empty()) {
    try {
      oracle = std::make_unique<MinEnergyOracle>(robot, config.oracle);
    } catch (const std::exception& e) {
      refusal = std::string("F cannot make its oracle: ") + e.what();
    }
  }
  std::mutex mpi_mutex;
  std::atomic<int> solved{0};
  auto ask = [&](const std::string& message) {
    std::lock_guard<std::mutex> lock(mpi_mutex);
    SendText(message, 0, RequestTag(phase));
    int index = -1;
    Check(MPI_Recv(&index, 1, MPI_INT, 0, AssignTag(phase), MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    return index;
  };
  ParallelFor(threads, threads, [&](int) {
    const int total = static_cast<int>(tasks.tasks.size());
    for (int index = ask(refusal.empty() ? "Q" : refusal); index >= 0;) {
      std::string message;
      if (index >= total) {
        message = "F failed on task " + std::to_string(index) + ": outside its grid";
      } else {
        try {
          message = Encode(SolveDatasetTask(config, *oracle, tasks.tasks[index]));
          ++solved;
        } catch (const std::exception& e) {
          message = "F failed on task " + std::to_string(index) + ": " + e.what();
        }
      }
      index = ask(message);
    }
  });
  return solved;
}

}  // namespace

bool Available() { return true; }

Session::Session() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) throw DatasetError("MPI is already initialised in this process");
  int provided = MPI_THREAD_SINGLE;
  Check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw DatasetError("the MPI library does not support MPI_THREAD_SERIALIZED");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() { MPI_Finalize(); }

DatasetSummary GenerateDatasetOnRanks(Session& session, const DatasetConfig& config,
                                      const dynamics::Robot& robot, const GridExpansion& tasks,
                                      const std::string& out_dir, const GenerateOptions& options) {
  const int phase = session.phase_++;
  std::string why;
  if (!options.IsValid(&why)) throw DatasetError(why);
  if (options.farm != nullptr || options.shard_count != 1) {
    throw DatasetError("a generation on MPI ranks takes no shard and no task farm");
  }
  if (session.rank() != 0) {
    const auto start = std::chrono::steady_clock::now();
    DatasetSummary summary;
    if (BroadcastFlag(0) == 1) {
      summary.computed = ServeAsWorker(config, robot, tasks, options.threads, phase);
    }
    if (BroadcastFlag(0) != 1) throw DatasetError("stopped: rank 0 reported a failure");
    summary.complete = true;
    summary.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
  }
  RootFarm farm(options.threads, phase, IdentityText(config, robot, tasks));
  GenerateOptions root_options = options;
  root_options.farm = &farm;
  DatasetSummary summary;
  try {
    summary = GenerateDataset(config, robot, tasks, out_dir, root_options);
  } catch (...) {
    if (!farm.started()) BroadcastFlag(0);
    BroadcastFlag(0);
    throw;
  }
  if (!farm.started()) BroadcastFlag(0);
  BroadcastFlag(1);
  return summary;
}

}  // namespace ecotraj::ocp::mpi
