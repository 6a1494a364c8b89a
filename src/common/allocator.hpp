#pragma once
// Process-wide tuning of glibc's allocator for the command-line tool and the benchmarks (never
// called by the library itself, which leaves the host process's allocator alone).
//
// A fit builds and frees a Ceres problem per start (Jacobians of 2000 x 8 doubles and their Jet
// scratch), a wagon run its trace. glibc by default returns the freed top of the heap to the
// kernel once it exceeds 128 kB and serves blocks above 128 kB by mmap, so every start faults
// its working set back in: on a 2000-sample decay fit that was a fifth of the time. Keeping up to
// 256 MB of freed memory and serving blocks below 32 MB from the heap removes that.
namespace uicfit {

void tune_allocator();

}  // namespace uicfit
