// One program at a time on the robot's devices: with another process
// holding the lock (a python3 standing in for a second corvidd or a
// srf02-tool), the I2C bus and the motor driver's tty are refused by name,
// the holder's pid in the message; free again, they open, the tty
// exclusive.
#include "corvid/drivers/device_lock.hpp"
#include "corvid/drivers/i2c_bus.hpp"

#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

using namespace corvid;

namespace {

// python3 running `script` with `path` as its argument: natively, also
// when this test runs under qemu-user, so that what it sees is the
// kernel's, not the emulator's.
pid_t spawn_python(const char* script, const std::string& path, int out_fd) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (out_fd >= 0) ::dup2(out_fd, 1);
    ::execlp("python3", "python3", "-c", script, path.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

// python3 holding a POSIX write lock on `path` until destroyed.
class LockHolder {
 public:
  explicit LockHolder(const std::string& path) {
    int out[2];
    REQUIRE(::pipe(out) == 0);
    pid_ = spawn_python(
        "import fcntl, os, sys, time\n"
        "fd = os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY)\n"
        "fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
        "print('locked', flush=True)\n"
        "time.sleep(60)\n",
        path, out[1]);
    ::close(out[1]);
    // Its whole line, polled with a deadline: python3 starts in well
    // under a second natively, in a few beside the emulated suite.
    std::string said;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (said.find('\n') == std::string::npos && std::chrono::steady_clock::now() < until) {
      pollfd p{out[0], POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buffer[64];
      const ssize_t n = ::read(out[0], buffer, sizeof buffer);
      if (n <= 0) break;
      said.append(buffer, static_cast<std::size_t>(n));
    }
    ::close(out[0]);
    if (said != "locked\n") ::kill(pid_, SIGKILL);  // the destructor will not run
    REQUIRE(said == "locked\n");
  }
  ~LockHolder() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  LockHolder(const LockHolder&) = delete;
  LockHolder& operator=(const LockHolder&) = delete;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

// python3 opening `path`: 0 when it could, else the errno (EBUSY:
// TIOCEXCL). As nobody when the suite runs as root, whom TIOCEXCL lets
// through; else as the suite's own user, who is not root either.
int open_unprivileged(const std::string& path) {
  const pid_t pid = spawn_python(
      "import os, sys\n"
      "if os.geteuid() == 0:\n"
      "    os.setgid(65534)\n"
      "    os.setuid(65534)\n"
      "try:\n"
      "    os.close(os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY))\n"
      "except OSError as e:\n"
      "    sys.exit(e.errno)\n",
      path, -1);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("a device another program holds is refused, naming its pid; free, it locks") {
  const auto dir = test::scratch_dir("device_lock_file");
  const std::string path = (dir / "device").string();
  { std::ofstream(path) << ""; }
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  REQUIRE(fd >= 0);
  {
    LockHolder holder(path);
    CHECK(lock_device(fd, path) == path + " is in use by pid " + std::to_string(holder.pid()) +
                                       " (python3): one program drives the robot's devices at a time; stop it first");
  }
  CHECK(lock_device(fd, path).empty());
  ::close(fd);
}

TEST_CASE("the I2C bus is locked before its first transfer") {
  const auto dir = test::scratch_dir("device_lock_i2c");
  const std::string path = (dir / "i2c-3").string();
  { std::ofstream(path) << ""; }
  {
    LockHolder holder(path);
    LinuxI2cBus bus(path);
    CHECK(bus.open() == path + " is in use by pid " + std::to_string(holder.pid()) +
                            " (python3): one program drives the robot's devices at a time; stop it first");
    CHECK_FALSE(bus.is_open());
  }
  // Free: it goes on to the adapter check, which a plain file fails.
  LinuxI2cBus bus(path);
  CHECK_THAT(bus.open(), Catch::Contains("not an I2C adapter"));
}

TEST_CASE("the motor driver's tty is locked and made exclusive") {
  // A pty stands in for the UART (LibSerialPort::open claims its port
  // through claim_serial_port; libserialport itself finds no pty in sysfs).
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  const std::string path = ::ptsname(master);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  REQUIRE(fd >= 0);
  {
    LockHolder holder(path);
    CHECK_THAT(claim_serial_port(fd, path),
               Catch::StartsWith(path + " is in use by pid " + std::to_string(holder.pid()) + " (python3)"));
  }
  // Anyone may open it until it is claimed; refused above, it was not.
  REQUIRE(::chmod(path.c_str(), 0666) == 0);
  CHECK(open_unprivileged(path) == 0);
  CHECK(claim_serial_port(fd, path).empty());
  // TIOCEXCL: a further open(2) by anyone but root fails with EBUSY.
  CHECK(open_unprivileged(path) == EBUSY);
  ::close(fd);
  ::close(master);
}
