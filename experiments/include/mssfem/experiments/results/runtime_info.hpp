#pragma once
#include <string>

namespace mssfem::experiments {
/// The shared library that provides BLAS dgemm_ in this process (resolved path), or a note
/// when none is loaded. Printed at startup: OpenBLAS is required for CHOLMOD/UMFPACK speed.
std::string blas_library();
}  // namespace mssfem::experiments
