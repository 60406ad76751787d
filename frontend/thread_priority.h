// Real-time scheduling for the live path's light, latency-bound threads (the GigE source's pacing
// and trigger threads, the Aravis stream receivers, the virtual rig's camera threads): on a
// saturated 2-core machine a wake-up of such a thread at normal priority waits behind the
// tracker's threads for up to a scheduler slice, which delays a trigger past the virtual cameras'
// check and the set by a whole period (benchmarks/README.md, "Session 8: zc8").
#ifndef COLLINEAR_FRONTEND_THREAD_PRIORITY_H_
#define COLLINEAR_FRONTEND_THREAD_PRIORITY_H_

#include <string>

namespace collinear {

// Puts the calling thread under SCHED_FIFO at `priority` (1..99). False when not permitted
// (no CAP_SYS_NICE / RLIMIT_RTPRIO) or priority out of range, with the reason in *error; the
// thread then keeps its policy. priority <= 0: does nothing and returns true.
bool SetCurrentThreadRealtime(int priority, std::string* error);

// SetCurrentThreadRealtime; when it is refused, one line on stderr per `who` and process
// ("<who>: SCHED_FIFO <priority> not permitted (<why>); <who>'s threads stay at normal priority").
void SetCurrentThreadRealtimeOrWarn(int priority, const char* who);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_THREAD_PRIORITY_H_
