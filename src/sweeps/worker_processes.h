// Forked worker processes for a sweep: a queue index they share, a pipe each back to the parent,
// and their errors carried over to the parent's thread.
#pragma once
#include <sys/types.h>

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <vector>

namespace pvsim::sweeps {

/// What the workers of one sweep share across processes: the next episode of the queue, whether
/// to stop taking more (a worker failed), and the parent's interrupt, which the children's
/// episodes watch.
struct SharedQueue {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::atomic<bool> interrupt{false};
};

/// Runs a sweep's workers as child processes of this one, so that each has an OpenGL driver of
/// its own: two OSMesa contexts of one process share llvmpipe's rasteriser and its lock (two
/// worker threads ran 1.69× one worker's episodes per second, two processes 1.95×;
/// docs/sweeps.md). The parent only collects what the children send.
class WorkerProcesses {
 public:
  /// The child's side of its pipe: sends one message to the parent.
  using Send = std::function<void(const std::string& message)>;

  /// Maps the shared queue.
  /// @throws InternalError when the shared memory cannot be mapped.
  WorkerProcesses();
  /// Ends and reaps children still running (the parent is unwinding from an error).
  ~WorkerProcesses();

  WorkerProcesses(const WorkerProcesses&) = delete;
  WorkerProcesses& operator=(const WorkerProcesses&) = delete;

  /// The queue the children take work from; set it up before Run.
  SharedQueue& queue() { return *queue_; }

  /// Forks `count` children; child i runs `work(i, send)` and exits. Meanwhile this process calls
  /// `receive(message)` for every message, in the order they arrive, and copies `interrupt` to
  /// queue().interrupt within 50 ms. The children ignore SIGINT and SIGTERM (the parent decides)
  /// and die with the parent. Returns when every child has ended.
  /// @throws the first child's error: an InputError as it was thrown; any other as InternalError
  /// with its message; InternalError for a child that died without saying why (a signal, say).
  /// Whatever `receive` throws stops the children and is rethrown.
  void Run(int count, const std::function<void(int, const Send&)>& work,
           const std::function<void(const std::string&)>& receive,
           const std::atomic<bool>* interrupt);

 private:
  struct Child {
    pid_t pid = -1;
    int fd = -1;          // the read end of its pipe, -1 once it reached end of file
    std::string pending;  // bytes of a message not yet whole
    bool reported_error = false;
  };

  void Fork(int index, const std::function<void(int, const Send&)>& work);
  // Reads what `child` sent and hands its whole messages on; false at end of file.
  bool Drain(Child& child, const std::function<void(const std::string&)>& receive);
  void Reap(Child& child);
  void StopAll();

  SharedQueue* queue_ = nullptr;
  std::vector<Child> children_;
  std::exception_ptr first_error_;
};

/// Whether a sweep may fork its workers: no renderer has been made in this process yet.
bool CanForkWorkers();

}  // namespace pvsim::sweeps
