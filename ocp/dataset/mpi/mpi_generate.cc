// The MPI task farm. Messages of generation `phase` (one per GenerateDatasetOnRanks call), from
// worker thread T of a rank to rank 0, all on tag RequestTag(phase), as text "K" "T;" payload:
//   'Q'                  a request for one task; rank 0 answers on tag ReplyTag(phase, T) with
//                        an int: the task index, or -1: no more (the thread's last answer)
//   'R' entry \n rows    a finished task (the partial store's JSON entry and rows)
//   'F' why              the thread cannot go on (its last message): "failed on task 7: ..."
//                        or "has another dataset than rank 0 ..."; its tasks not returned are
//                        never written
// A worker thread keeps one request in flight while it solves, so the next task is there when
// the current one is done: rank 0's replies can then come at its leisure (it polls every
// millisecond) without idling the worker. Rank 0 serves until every thread has been told -1 (or
// failed) and every task handed out has come back.
// Around the farm, broadcasts from rank 0: whether tasks are to be served (the directory is
// usable and not already complete), then its dataset identity (identity.h), which every rank
// checks against its own (ranks started with other files or options would solve other tasks
// under the same indices: such a rank fails instead), and at the end whether the generation
// succeeded. Only rank 0's main thread calls MPI there (its solver threads do not); on the other
// ranks the solver threads call it one at a time (MPI_THREAD_SERIALIZED).
#include "ecotraj/ocp/dataset/mpi/mpi_generate.h"

#include <mpi.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdlib>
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
constexpr int kMaxThreadsPerRank = 256;
int RequestTag(int phase) { return kTagBase + (kMaxThreadsPerRank + 1) * phase; }
int ReplyTag(int phase, int thread) { return RequestTag(phase) + 1 + thread; }

void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw DatasetError(std::string("MPI: ") + what + " failed");
}

std::string Encode(const FinishedTrajectory& f) {
  Json entry = ToJson(f.record);
  entry["ok"] = f.record.ok();
  return entry.dump() + "\n" + f.rows;
}

FinishedTrajectory Decode(const std::string& message) {
  const size_t newline = message.find('\n');
  if (newline == std::string::npos) throw DatasetError("a result message has no record");
  Json entry = Json::parse(message.begin(), message.begin() + newline);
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

int Size() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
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

    // Serve the other ranks until each of their threads has been told there is no more (or
    // failed) and every task handed out has come back.
    struct Thread {
      int outstanding = 0;  // tasks handed out, not returned
      bool ended = false;   // told -1, or failed
    };
    std::vector<std::vector<Thread>> threads(Size());
    std::string message;
    int active = remote_threads, outstanding = 0;
    while (active > 0 || outstanding > 0) {
      int flag = 0;
      MPI_Status status;
      Check(MPI_Iprobe(MPI_ANY_SOURCE, RequestTag(phase_), MPI_COMM_WORLD, &flag, &status),
            "MPI_Iprobe");
      if (!flag) {
        std::this_thread::sleep_for(std::chrono::microseconds(1000));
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
      // "K" "T;" payload
      const char kind = message.empty() ? '?' : message[0];
      const size_t semicolon = message.find(';');
      int t = -1;
      if (semicolon != std::string::npos && semicolon > 1 && semicolon <= 4) {
        t = std::atoi(message.substr(1, semicolon - 1).c_str());
      }
      if (source <= 0 || source >= Size() || t < 0 || t >= kMaxThreadsPerRank) {
        throw DatasetError("rank " + std::to_string(source) +
                           " sent a message ecotraj does not send; the job cannot go on");
      }
      if (static_cast<int>(threads[source].size()) <= t) threads[source].resize(t + 1);
      Thread& from = threads[source][t];
      const std::string payload = message.substr(semicolon + 1);
      if (kind == 'Q') {
        const int k = next++;
        const int index = k < count ? todo[k] : -1;
        Check(MPI_Send(&index, 1, MPI_INT, source, ReplyTag(phase_, t), MPI_COMM_WORLD),
              "MPI_Send");
        if (index >= 0) {
          ++from.outstanding;
          ++outstanding;
        } else if (!from.ended) {
          from.ended = true;
          --active;
        }
      } else if (kind == 'R') {
        --from.outstanding;
        --outstanding;
        try {
          finished(Decode(payload));
        } catch (const std::exception& e) {
          fail("the result rank " + std::to_string(source) + " sent cannot be stored: " + e.what());
        }
      } else {
        fail("rank " + std::to_string(source) + " " +
             (kind == 'F' ? payload : std::string("sent a message of unknown kind")));
        outstanding -= from.outstanding;
        from.outstanding = 0;
        if (!from.ended) {
          from.ended = true;
          --active;
        }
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
      refusal = "has another dataset than rank 0 (another config, robot files or grid): " +
                std::string("every rank must be started with the same files and options");
    }
  } catch (const std::exception& e) {
    refusal = std::string("cannot identify its dataset: ") + e.what();
  }
  std::unique_ptr<MinEnergyOracle> oracle;
  if (refusal.empty()) {
    try {
      oracle = std::make_unique<MinEnergyOracle>(robot, config.oracle);
    } catch (const std::exception& e) {
      refusal = std::string("cannot make its oracle: ") + e.what();
    }
  }
  std::mutex mpi_mutex;
  std::atomic<int> solved{0};
  ParallelFor(threads, threads, [&](int t) {
    const std::string from = std::to_string(t) + ";";
    auto send = [&](char kind, const std::string& payload) {
      std::lock_guard<std::mutex> lock(mpi_mutex);
      SendText(kind + from + payload, 0, RequestTag(phase));
    };
    if (!refusal.empty()) {
      send('F', refusal);
      return;
    }
    // One request in flight: its answer arrives while the thread solves.
    int incoming = -1;
    MPI_Request request = MPI_REQUEST_NULL;
    bool pending = false;
    auto ask = [&] {
      std::lock_guard<std::mutex> lock(mpi_mutex);
      Check(MPI_Irecv(&incoming, 1, MPI_INT, 0, ReplyTag(phase, t), MPI_COMM_WORLD, &request),
            "MPI_Irecv");
      SendText("Q" + from, 0, RequestTag(phase));
      pending = true;
    };
    auto await = [&] {  // the answer to the request in flight
      for (;;) {
        int flag = 0;
        {
          std::lock_guard<std::mutex> lock(mpi_mutex);
          Check(MPI_Test(&request, &flag, MPI_STATUS_IGNORE), "MPI_Test");
        }
        if (flag) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      pending = false;
      return incoming;
    };
    const int total = static_cast<int>(tasks.tasks.size());
    ask();
    for (int index = await(); index >= 0;) {
      ask();  // the next task, while this one is solved
      std::string result;
      char kind = 'R';
      if (index >= total) {
        kind = 'F';
        result = "failed on task " + std::to_string(index) + ": outside its grid";
      } else {
        try {
          result = Encode(SolveDatasetTask(config, *oracle, tasks.tasks[index]));
          ++solved;
        } catch (const std::exception& e) {
          kind = 'F';
          result = "failed on task " + std::to_string(index) + ": " + e.what();
        }
      }
      send(kind, result);
      if (kind == 'F') {
        await();  // the answer to the request in flight, which rank 0 sends before it reads 'F'
        return;
      }
      index = await();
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
  if (options.threads > kMaxThreadsPerRank) {
    throw DatasetError("threads = " + std::to_string(options.threads) + " per rank must be <= " +
                       std::to_string(kMaxThreadsPerRank) + " on MPI ranks");
  }
  if (session.rank() != 0) {
    const auto start = std::chrono::steady_clock::now();
    DatasetSummary summary;
    if (BroadcastFlag(0) == 1) {
      summary.computed = ServeAsWorker(config, robot, tasks, options.threads, phase);
    }
    // When rank 0 failed, it reports why and exits non-zero; this rank only stops.
    summary.complete = BroadcastFlag(0) == 1;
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
