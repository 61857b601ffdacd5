#pragma once
// The runner of a frame's independent pieces (the background mesh's bands of cell rows, the
// detection strips, the star measurements): core cuts the work, the caller decides where it
// runs. Core starts no thread.

#include <functional>

namespace startrack::image {

// Runs job(0) ... job(count - 1), each exactly once, in any order and on any threads, and
// returns when all have finished (rethrowing a job's exception). Core starts no thread: the
// caller's runner does (the daemon's pipeline lends its idle workers). An empty runner runs
// nothing itself: the work then runs as a single pass on the calling thread.
using TileRunner = std::function<void(int count, const std::function<void(int)>& job)>;

}  // namespace startrack::image
