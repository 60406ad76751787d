#include "frontend/thread_priority.h"

#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <iostream>
#include <mutex>
#include <set>

namespace collinear {

bool SetCurrentThreadRealtime(int priority, std::string* error) {
  if (priority <= 0) return true;
  if (priority > sched_get_priority_max(SCHED_FIFO)) {
    *error = "priority " + std::to_string(priority) + " above SCHED_FIFO's maximum";
    return false;
  }
  sched_param p{};
  p.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (rc != 0) {
    *error = std::strerror(rc);
    return false;
  }
  return true;
}

void SetCurrentThreadRealtimeOrWarn(int priority, const char* who) {
  std::string why;
  if (SetCurrentThreadRealtime(priority, &why)) return;
  static std::mutex mu;
  static std::set<std::string> warned;
  std::lock_guard<std::mutex> lock(mu);
  if (!warned.insert(who).second) return;
  std::cerr << who << ": SCHED_FIFO " << priority << " not permitted (" << why << "); " << who
            << "'s threads stay at normal priority\n";
}

}  // namespace collinear
