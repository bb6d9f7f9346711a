#pragma once
// Ctrl-C (SIGINT), SIGTERM and SIGHUP during a run leave nothing partial: the temporary file
// being written at that moment is removed, then the process ends as the signal would have
// ended it. Signals are process-wide, so this one registration is too.
#include <string>

namespace hab {

void install_interrupt_handlers();

// While alive, `path` is the file removed on an interrupt (at most one at a time: outputs are
// written one after another).
class PendingTemporaryFile {
public:
    explicit PendingTemporaryFile(const std::string& path);
    ~PendingTemporaryFile();
    PendingTemporaryFile(const PendingTemporaryFile&) = delete;
    PendingTemporaryFile& operator=(const PendingTemporaryFile&) = delete;
};

}  // namespace hab
