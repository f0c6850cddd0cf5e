// Dataset generation over the ranks of an MPI job: `mpirun -n N ecotraj dataset ...`.
//
// Rank 0 owns the output directory: it checks it, resumes from its partial store
// (partial_store.h), hands the tasks left to solve out one at a time to whichever rank asks next
// (solve times vary tenfold across a grid, so a fixed split would leave ranks idle), solves tasks
// itself on `GenerateOptions::threads` threads meanwhile, stores every trajectory a rank sends
// back as soon as it arrives, and writes samples.csv and meta.json, byte-identical to a
// single-process run (generate.h). The other ranks only solve: they need no access to the
// directory. A job that is killed (a rank dies, the allocation ends) leaves the trajectories
// stored so far; the next run, with any number of ranks or none, continues from them. A rank
// whose solve fails is reported by rank 0 (the rank, the task and why) and its task is never
// written as data.
//
// Every rank calls GenerateDatasetOnRanks with the same arguments, in the same order for each
// dataset (it is collective). MPI itself is kept out of this header.
#pragma once

#include <memory>
#include <string>

#include "ecotraj/ocp/dataset/generate.h"

namespace ecotraj::ocp::mpi {

/// The number of ranks of the job this process was started in by an MPI launcher (mpirun's
/// OMPI_COMM_WORLD_SIZE, or PMI_SIZE as srun and MPICH's launchers set), or 0 when it was not
/// started by one. Available whether or not ecotraj was built with MPI.
int LaunchedRanks();

/// Whether this build can run on MPI ranks (ecotraj built with an MPI library).
bool Available();

/// MPI for the lifetime of the object: MPI_Init_thread on construction, MPI_Finalize on
/// destruction. One per process. Throws DatasetError when the build has no MPI or the library
/// cannot give the thread support needed.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0;
  int size_ = 1;
  int phase_ = 0;  // how many collective generations have run (separates their messages)
  friend DatasetSummary GenerateDatasetOnRanks(Session&, const DatasetConfig&,
                                               const dynamics::Robot&, const GridExpansion&,
                                               const std::string&, const GenerateOptions&);
};

/// Collective GenerateDataset (generate.h) of `tasks` into `out_dir`.
/// Rank 0: returns what GenerateDataset returns (computed: the tasks solved in this run by all
/// ranks), and throws what it throws, also when another rank failed (the message names it).
/// Other ranks: return a summary whose `computed` counts the tasks this rank solved and whose
/// `complete` says whether rank 0 wrote the files: false when rank 0 failed (rank 0 throws and
/// reports it; the others stop quietly, so that the job's one message is rank 0's and the
/// launcher does not abort rank 0 before it is printed). options.progress is called on rank 0 only;
/// options.farm and the shard options must be left at their defaults.
DatasetSummary GenerateDatasetOnRanks(Session& session, const DatasetConfig& config,
                                      const dynamics::Robot& robot, const GridExpansion& tasks,
                                      const std::string& out_dir, const GenerateOptions& options);

}  // namespace ecotraj::ocp::mpi
