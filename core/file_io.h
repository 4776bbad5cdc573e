#pragma once
// Output files are written whole or not at all: everything goes to "<path>.tmp-<pid>" in the
// same folder, is flushed and closed, and is renamed over <path> only when complete. A SIGINT or
// SIGTERM during a write removes the temporary file before the process exits.
#include <functional>
#include <string>
#include <string_view>

namespace obscura {
// Calls write_to(temp_path), which must create and close temp_path, then renames it to path.
// On any failure the temporary is removed and an Error naming path is thrown.
void write_atomically(const std::string& path, const std::function<void(const std::string& temp_path)>& write_to);
void write_text_file(const std::string& path, std::string_view text);
// Creates (or truncates) path and writes the bytes with write(2), checking every call and the
// close: throws Error(strerror) on any failure, ENOSPC included. For write_atomically's callbacks.
void write_file_bytes(const std::string& path, const void* data, size_t size);
// Creates dir (and parents); Error if it cannot, or if it exists and is not a writable folder.
void ensure_output_dir(const std::string& dir);
// Installs the SIGINT/SIGTERM handler that removes in-flight temporaries (idempotent).
void install_interrupt_cleanup();
}  // namespace obscura
