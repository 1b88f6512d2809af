// OpenBLAS set-up for libtorch on this machine. Debian 12's OpenBLAS 0.3.21
// does not know the newest Xeons (family 6, model 207 here) and falls back to
// its Prescott (SSE3) kernels; and its own thread pool, next to libtorch's
// OpenMP threads, oversubscribes the cores and spins. Together they halve
// training speed. OpenBLAS reads its core type only when it is loaded, so
// this sets OPENBLAS_CORETYPE from the CPU's features and re-executes the
// program once; BLAS then runs one thread per caller (libtorch parallelises
// around it). A user's own OPENBLAS_CORETYPE / OPENBLAS_NUM_THREADS win.
#pragma once

namespace lsre::tools {

/// Call first in main(); returns only when no re-execution was needed.
void tune_openblas(char** argv);

}  // namespace lsre::tools
