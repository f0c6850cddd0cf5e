// The `ecotraj` command line, callable in-process.
//
//   ecotraj dynamics --robot NAME|PATH [--actuators FILE] --q a,b,... [--v ...] [--a ...] [--json]
//   ecotraj solve --robot NAME|PATH --q0 ... --qf ... --tf T [--json] [--out traj.csv] [--rate HZ]
//                 [--segments N] [--degree D] [--knot-grading G] [--max-iterations K]
//   ecotraj dataset --robot NAME|PATH [--config FILE] --out DIR [--threads K]
//                   [--shard i/N|slurm] [--merge DIR,...] [--sets grid,inside,outside]
//   mpirun -n N ecotraj dataset ...   (the same, on N MPI ranks)
//   ecotraj train --robot NAME --data DIR --model nn|naive-nn|gp|naive-gp --out FILE [--members M]
//                 [--hidden 50,50] [--weight-decay W] [--split sample|trajectory] [--threads K]
//                 [--curves FILE] [--init FILE] [--energy-weight MU] [--energy-intervals K]
//                 [--energy-tasks K] [--energy-unlabelled K]
//   ecotraj plan --model FILE --q0 ... --qf ... --tf T [--robot NAME|PATH] [--rate HZ]
//                [--samples N] [--refine 20it|5ms] [--json] [--out traj.csv]
//   ecotraj plan --model FILE --tasks tasks.csv --out-dir DIR [--threads K] [--trajectories]
//   ecotraj reproduce pendulum|scara|ur5e|all --out DIR [--threads K] [--bc-tasks N] [--al-k K]
//                     [--quick]
//
// `ecotraj COMMAND --help` lists every option; experiments/README.md documents the outputs.
//
// Exit status: 0 on success, 1 when the input is refused (bad robot, wrong sizes, NaN, ...) or a
// run fails, 2 for command-line usage errors, 3 when a solve did not converge or its
// verification failed (for `dataset`: when any trajectory failed; it is listed in meta.json) (the
// result is still printed, marked as not optimal). Errors go to `err` as one line naming the
// problem.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace ecotraj::cli {

/// Runs the command line with `args` (without the program name).
int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace ecotraj::cli
