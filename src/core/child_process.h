// Forking a child that reports to its parent over a pipe, for work that must not share the
// parent's process: a mesh conversion that may never return, a sweep worker with a GL driver of
// its own.
#pragma once
#include <sys/types.h>

#include <cstddef>

namespace pvsim {

/// One end of a fork: `pid` is the child's in the parent and 0 in the child; the parent holds
/// `read_fd` (the child's `write_fd` is closed there) and the child `write_fd` (its `read_fd` is
/// closed). Both ends are close-on-exec.
struct ForkedChild {
  pid_t pid = -1;
  int read_fd = -1;
  int write_fd = -1;
};

/// Makes the pipe and forks. False when either fails (errno says why; nothing is left open).
bool ForkWithPipe(ForkedChild& child);

/// Writes all `size` bytes to `fd`, again after a signal; false on an error (errno says which).
bool WriteAll(int fd, const char* data, std::size_t size);

}  // namespace pvsim
