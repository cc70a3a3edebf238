// SIGTERM / SIGINT as a stop flag for a process's main loop (actor, learner, trainer).
#ifndef RMARL_BASE_STOP_SIGNAL_H_
#define RMARL_BASE_STOP_SIGNAL_H_

#include <atomic>
#include <csignal>

namespace rmarl {

// Installs handlers for SIGTERM and SIGINT that set the returned flag (once per process).
inline const std::atomic<bool>* StopOnSignals() {
  static std::atomic<bool> stop{false};
  static const bool installed = [] {
    auto handler = [](int) { stop = true; };
    std::signal(SIGTERM, handler);
    std::signal(SIGINT, handler);
    return true;
  }();
  (void)installed;
  return &stop;
}

}  // namespace rmarl

#endif  // RMARL_BASE_STOP_SIGNAL_H_
