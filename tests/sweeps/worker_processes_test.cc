// The sweep's worker processes on their own: what children send arrives whole, their errors reach
// the parent with their type and text, a child that dies is reported, an interrupt reaches the
// children, and a parent that fails while receiving stops them.
#include "sweeps/worker_processes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <set>
#include <stdexcept>
#include <thread>

#include "core/errors.h"

namespace pvsim::sweeps {
namespace {

TEST(WorkerProcessesTest, EveryItemOfTheQueueIsSentOnceFromOtherProcesses) {
  constexpr std::size_t kItems = 200;
  WorkerProcesses workers;
  SharedQueue& queue = workers.queue();
  const pid_t parent = ::getpid();
  std::multiset<std::size_t> received;
  std::set<std::string> senders;
  workers.Run(
      3,
      [&queue, parent](int, const WorkerProcesses::Send& send) {
        for (std::size_t item = queue.next.fetch_add(1); item < kItems;
             item = queue.next.fetch_add(1)) {
          // Long enough to take several reads of the pipe.
          const std::string padding(item * 97 % 70000, 'x');
          send(std::to_string(item) + " " + std::to_string(::getpid()) + " " +
               std::to_string(::getpid() != parent) + " " + padding);
        }
      },
      [&](const std::string& message) {
        std::size_t item = 0;
        long pid = 0;
        int child = 0;
        ASSERT_EQ(std::sscanf(message.c_str(), "%zu %ld %d", &item, &pid, &child), 3);
        EXPECT_EQ(child, 1);
        EXPECT_EQ(message.size() - message.find_last_of(' ') - 1, item * 97 % 70000);
        received.insert(item);
        senders.insert(std::to_string(pid));
      },
      nullptr);
  ASSERT_EQ(received.size(), kItems);
  for (std::size_t item = 0; item < kItems; ++item) EXPECT_EQ(received.count(item), 1u) << item;
  EXPECT_GE(senders.size(), 1u);
  EXPECT_EQ(senders.count(std::to_string(::getpid())), 0u);
}

TEST(WorkerProcessesTest, AnInputErrorReachesTheParentWithItsFileFieldAndProblem) {
  WorkerProcesses workers;
  try {
    workers.Run(
        2,
        [](int index, const WorkerProcesses::Send& send) {
          send("before");
          if (index == 1) throw InputError("spec.yaml", "target.texture", "cannot be read");
        },
        [](const std::string&) {}, nullptr);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), "spec.yaml");
    EXPECT_EQ(error.field(), "target.texture");
    EXPECT_EQ(error.problem(), "cannot be read");
  }
  EXPECT_TRUE(workers.queue().stop.load());
}

TEST(WorkerProcessesTest, OtherErrorsAndDeathsAreInternalErrorsThatSayWhat) {
  WorkerProcesses thrower;
  try {
    thrower.Run(
        1, [](int, const WorkerProcesses::Send&) { throw std::runtime_error("mj_step: NaN"); },
        [](const std::string&) {}, nullptr);
    FAIL() << "no error";
  } catch (const InternalError& error) {
    EXPECT_STREQ(error.what(), "mj_step: NaN");
  }
  WorkerProcesses dying;
  try {
    dying.Run(
        2,
        [](int index, const WorkerProcesses::Send&) {
          if (index == 1) std::raise(SIGKILL);  // as the kernel's OOM killer would
        },
        [](const std::string&) {}, nullptr);
    FAIL() << "no error";
  } catch (const InternalError& error) {
    EXPECT_NE(std::string(error.what()).find("sweep worker process 1 was killed by signal 9"),
              std::string::npos)
        << error.what();
  }
}

TEST(WorkerProcessesTest, TheParentsInterruptReachesTheChildren) {
  WorkerProcesses workers;
  SharedQueue& queue = workers.queue();
  std::atomic<bool> interrupt{false};
  int messages = 0;
  workers.Run(
      2,
      [&queue](int, const WorkerProcesses::Send& send) {
        send("started");
        while (!queue.interrupt.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        send("interrupted");
      },
      [&](const std::string& message) {
        ++messages;
        if (message == "started") interrupt.store(true);  // as a signal handler would
      },
      &interrupt);
  EXPECT_EQ(messages, 4);
}

TEST(WorkerProcessesTest, AFailureWhileReceivingStopsTheChildren) {
  WorkerProcesses workers;
  EXPECT_THROW(
      workers.Run(
          2,
          [](int, const WorkerProcesses::Send& send) {
            for (;;) {
              send("record");
              std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
          },
          [](const std::string&) { throw InputError("trials.jsonl", "", "disk full"); }, nullptr),
      InputError);
  EXPECT_TRUE(workers.queue().stop.load());
}

}  // namespace
}  // namespace pvsim::sweeps
