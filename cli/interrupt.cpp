#include "cli/interrupt.hpp"

#include <signal.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <stdexcept>

namespace hab {
namespace {

// Read by the signal handler: a plain buffer and a flag, nothing that allocates or locks.
char pending_path[4096];
volatile std::sig_atomic_t pending = 0;

extern "C" void remove_pending_and_reraise(int signal_number) {
    if (pending) ::unlink(pending_path);
    std::signal(signal_number, SIG_DFL);
    ::raise(signal_number);
}

}  // namespace

void install_interrupt_handlers() {
    for (int s : {SIGINT, SIGTERM, SIGHUP}) std::signal(s, remove_pending_and_reraise);
}

PendingTemporaryFile::PendingTemporaryFile(const std::string& path) {
    if (path.size() >= sizeof(pending_path)) throw std::runtime_error("output path is too long: " + path);
    pending = 0;
    std::memcpy(pending_path, path.c_str(), path.size() + 1);
    pending = 1;
}

PendingTemporaryFile::~PendingTemporaryFile() { pending = 0; }

}  // namespace hab
