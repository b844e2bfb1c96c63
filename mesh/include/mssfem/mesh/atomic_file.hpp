#pragma once
// Results are written to "<path>.tmp.<pid>" and renamed into place, so an interrupted run never
// leaves a truncated file that looks valid.
#include <functional>
#include <iosfwd>
#include <string>

namespace mssfem {

/// Calls write(stream) on a temporary file, flushes, checks the stream and renames it to path.
/// On any failure the temporary is removed and the exception propagates.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);

/// For writers that take a file name (VTK): write(tmp_path) then rename to path.
void write_atomically_to_path(const std::string& path,
                              const std::function<void(const std::string& tmp_path)>& write);

}  // namespace mssfem
