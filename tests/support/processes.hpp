#pragma once
// Child processes for tests: run a command with a memory limit and measure its peak memory,
// start one and kill it, fork a function. POSIX only.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace mvp::test {

// Under AddressSanitizer a process reserves terabytes of address space, so RLIMIT_AS cannot be
// used; peak RSS (which the sanitizer inflates by a bounded factor) still bounds memory.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool address_sanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool address_sanitizer = true;
#else
inline constexpr bool address_sanitizer = false;
#endif
#else
inline constexpr bool address_sanitizer = false;
#endif

struct ChildResult {
  int exit_code = -1;  // -1 if killed by a signal
  int signal = 0;      // the signal that ended it, 0 if it exited
  long max_rss_kb = 0;
  std::string output;  // stdout and stderr together
};

// A started child: argv[0] is the program's path; its stdout and stderr go to a pipe.
class Child {
 public:
  // address_space_bytes > 0: RLIMIT_AS in the child (ignored under AddressSanitizer).
  explicit Child(const std::vector<std::string>& argv, long long address_space_bytes = 0) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      ::dup2(fds[1], 2);
      ::close(fds[0]);
      ::close(fds[1]);
      if (address_space_bytes > 0 && !address_sanitizer) {
        const rlimit lim{static_cast<rlim_t>(address_space_bytes),
                         static_cast<rlim_t>(address_space_bytes)};
        ::setrlimit(RLIMIT_AS, &lim);
      }
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_fd_ = fds[0];
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      (void)wait();
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }

  pid_t pid() const { return pid_; }
  void kill(int sig = SIGKILL) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }

  // Reads its output to the end and reaps it.
  ChildResult wait() {
    ChildResult r;
    std::array<char, 4096> buf{};
    for (;;) {
      const ::ssize_t n = ::read(out_fd_, buf.data(), buf.size());
      if (n > 0) {
        r.output.append(buf.data(), static_cast<std::size_t>(n));
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      break;
    }
    int status = 0;
    rusage usage{};
    while (::wait4(pid_, &status, 0, &usage) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    r.max_rss_kb = usage.ru_maxrss;
    if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    return r;
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
};

inline ChildResult run_child(const std::vector<std::string>& argv,
                             long long address_space_bytes = 0) {
  Child c(argv, address_space_bytes);
  return c.wait();
}

// Runs f() in a forked child and returns how the child ended: its exit code (0 if f returns,
// 1 if it throws) or the signal that killed it.
inline ChildResult fork_and_run(const std::function<void()>& f) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    int code = 0;
    try {
      f();
    } catch (...) {
      code = 1;
    }
    ::_exit(code);  // no doctest teardown, no atexit handlers in the child
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  ChildResult r;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

}  // namespace mvp::test
