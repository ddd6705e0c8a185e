// Each message goes over the child's pipe as one frame: a kind byte, the payload's length (four
// bytes, little end first) and the payload.
#include "sweeps/worker_processes.h"

#include <poll.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>
#include <new>

#include "core/child_process.h"
#include "core/errors.h"
#include "render/renderer.h"

namespace pvsim::sweeps {
namespace {

constexpr char kMessage = 'M';
constexpr char kInputError = 'I';  // payload: file, field and problem, each ended by '\0'
constexpr char kOtherError = 'X';  // payload: what()
constexpr std::size_t kHeaderBytes = 5;
constexpr int kPollMs = 50;  // how soon an interrupt reaches the children

bool WriteFrame(int fd, char kind, const std::string& payload) {
  std::string frame(kHeaderBytes, '\0');
  frame[0] = kind;
  const auto size = static_cast<std::uint32_t>(payload.size());
  for (int b = 0; b < 4; ++b) frame[1 + b] = static_cast<char>((size >> (8 * b)) & 0xffu);
  frame += payload;
  return WriteAll(fd, frame.data(), frame.size());
}

std::string InputErrorPayload(const InputError& error) {
  std::string payload = error.file();
  payload += '\0';
  payload += error.field();
  payload += '\0';
  payload += error.problem();
  payload += '\0';
  return payload;
}

std::exception_ptr ErrorFromPayload(char kind, const std::string& payload) {
  if (kind == kInputError) {
    std::string parts[3];
    std::size_t begin = 0;
    for (std::string& part : parts) {
      const std::size_t end = payload.find('\0', begin);
      if (end == std::string::npos) break;
      part = payload.substr(begin, end - begin);
      begin = end + 1;
    }
    return std::make_exception_ptr(InputError(parts[0], parts[1], parts[2]));
  }
  return std::make_exception_ptr(InternalError(payload));
}

// The child's whole life: its work, its error if any, and _exit (never the parent's destructors).
[[noreturn]] void RunChild(int index, int fd,
                           const std::function<void(int, const WorkerProcesses::Send&)>& work) {
  // The parent decides when the sweep stops (it forwards interrupts through the shared queue);
  // if the parent dies, so does the child.
  std::signal(SIGINT, SIG_IGN);
  std::signal(SIGTERM, SIG_IGN);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() == 1) ::_exit(3);  // the parent died before prctl took effect
  int status = 0;
  try {
    work(index, [fd](const std::string& message) {
      if (!WriteFrame(fd, kMessage, message))
        throw InternalError(std::string("sweep worker: writing to the parent failed: ") +
                            std::strerror(errno));
    });
  } catch (const InputError& error) {
    WriteFrame(fd, kInputError, InputErrorPayload(error));
    status = 3;
  } catch (const std::exception& error) {
    WriteFrame(fd, kOtherError, error.what());
    status = 3;
  } catch (...) {
    WriteFrame(fd, kOtherError, "sweep worker: unknown exception");
    status = 3;
  }
  ::_exit(status);
}

std::string UnexplainedEnd(int index, int status) {
  const std::string worker = "sweep worker process " + std::to_string(index);
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    return worker + " was killed by signal " + std::to_string(signal) + " (" + ::strsignal(signal) +
           ")";
  }
  return worker + " exited with status " + std::to_string(WEXITSTATUS(status)) +
         " without reporting an error";
}

}  // namespace

bool CanForkWorkers() { return render::Renderer::ContextsMade() == 0; }

WorkerProcesses::WorkerProcesses() {
  void* memory = ::mmap(nullptr, sizeof(SharedQueue), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED)
    throw InternalError(std::string("mmap of the sweep's shared queue: ") + std::strerror(errno));
  static_assert(
      std::atomic<std::size_t>::is_always_lock_free && std::atomic<bool>::is_always_lock_free,
      "the shared queue's atomics must work across processes");
  queue_ = new (memory) SharedQueue();
}

WorkerProcesses::~WorkerProcesses() {
  StopAll();
  queue_->~SharedQueue();
  ::munmap(queue_, sizeof(SharedQueue));
}

void WorkerProcesses::Fork(int index, const std::function<void(int, const Send&)>& work) {
  ForkedChild forked;
  if (!ForkWithPipe(forked))
    throw InternalError(std::string("cannot start a sweep worker: ") + std::strerror(errno));
  if (forked.pid == 0) {
    for (const Child& sibling : children_) ::close(sibling.fd);
    RunChild(index, forked.write_fd, work);
  }
  Child child;
  child.pid = forked.pid;
  child.fd = forked.read_fd;
  children_.push_back(std::move(child));
}

bool WorkerProcesses::Drain(Child& child, const std::function<void(const std::string&)>& receive) {
  char buffer[1 << 16];
  const ssize_t got = ::read(child.fd, buffer, sizeof(buffer));
  if (got < 0 && errno == EINTR) return true;
  if (got <= 0) return false;
  child.pending.append(buffer, static_cast<std::size_t>(got));
  std::size_t at = 0;
  while (child.pending.size() - at >= kHeaderBytes) {
    std::uint32_t size = 0;
    for (int b = 0; b < 4; ++b)
      size |= static_cast<std::uint32_t>(static_cast<unsigned char>(child.pending[at + 1 + b]))
              << (8 * b);
    if (child.pending.size() - at - kHeaderBytes < size) break;
    const char kind = child.pending[at];
    const std::string payload = child.pending.substr(at + kHeaderBytes, size);
    at += kHeaderBytes + size;
    if (kind == kMessage) {
      receive(payload);
    } else {
      child.reported_error = true;
      queue_->stop.store(true);
      if (!first_error_) first_error_ = ErrorFromPayload(kind, payload);
    }
  }
  child.pending.erase(0, at);
  return true;
}

void WorkerProcesses::Reap(Child& child) {
  if (child.fd >= 0) ::close(child.fd);
  child.fd = -1;
  if (child.pid <= 0) return;
  int status = 0;
  while (::waitpid(child.pid, &status, 0) < 0 && errno == EINTR) {
  }
  child.pid = -1;
  const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!clean && !child.reported_error) {
    queue_->stop.store(true);
    if (!first_error_) {
      const auto index = static_cast<int>(&child - children_.data());
      first_error_ = std::make_exception_ptr(InternalError(UnexplainedEnd(index, status)));
    }
  }
}

void WorkerProcesses::StopAll() {
  queue_->stop.store(true);
  for (Child& child : children_) {
    if (child.pid > 0) ::kill(child.pid, SIGKILL);
    child.reported_error = true;  // killed here: not an error of its own
    Reap(child);
  }
}

void WorkerProcesses::Run(int count, const std::function<void(int, const Send&)>& work,
                          const std::function<void(const std::string&)>& receive,
                          const std::atomic<bool>* interrupt) {
  try {
    children_.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) Fork(i, work);
    std::vector<pollfd> polled;
    for (;;) {
      if (interrupt && interrupt->load()) queue_->interrupt.store(true);
      polled.clear();
      for (const Child& child : children_) {
        if (child.fd >= 0) polled.push_back({child.fd, POLLIN, 0});
      }
      if (polled.empty()) break;
      if (::poll(polled.data(), polled.size(), kPollMs) < 0 && errno != EINTR)
        throw InternalError(std::string("poll of the sweep workers: ") + std::strerror(errno));
      for (const pollfd& entry : polled) {
        if (entry.revents == 0) continue;
        for (Child& child : children_) {
          if (child.fd == entry.fd && !Drain(child, receive)) Reap(child);
        }
      }
    }
  } catch (...) {
    StopAll();
    throw;
  }
  if (first_error_) std::rethrow_exception(first_error_);
}

}  // namespace pvsim::sweeps
