#include "core/child_process.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

namespace pvsim {

bool ForkWithPipe(ForkedChild& child) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return false;
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int error = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    errno = error;
    return false;
  }
  child.pid = pid;
  if (pid == 0) {
    ::close(fds[0]);
    child.read_fd = -1;
    child.write_fd = fds[1];
  } else {
    ::close(fds[1]);
    child.read_fd = fds[0];
    child.write_fd = -1;
  }
  return true;
}

bool WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t written = ::write(fd, data, size);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) return false;
    data += written;
    size -= static_cast<std::size_t>(written);
  }
  return true;
}

}  // namespace pvsim
