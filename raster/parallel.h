// The worker pool of lfm: every parallel loop (the rasterizer's bands of rows, the scanner's
// views, visibility's views, resampling's textures and view maps, factorization's matrices)
// runs through parallel_for, so there is one pool and one rule for determinism. It lives in
// raster/, the bottom layer, because both libraries use it and raster/ depends on nothing above.
//
// Determinism: items are handed out in index order; an item's output must depend only on its
// index (write into a slot of a pre-sized vector, never append), so results are identical for
// any thread count. Errors: when items throw, the exception of the lowest failing index is
// rethrown once every thread has stopped (every item below a failing one was already handed
// out, so which error is reported does not depend on timing); items not yet started are skipped.
//
// Does not implement: nested pools (a body that calls parallel_for runs its inner loop on the
// calling thread's share only when it passes threads = 1), work stealing, thread reuse between
// calls (a loop of a few hundred items costs far more than starting two threads).
#pragma once

#include <functional>

namespace lfm {

// Runs body(i) for every i in [0, count) on min(threads, count) threads, the caller included
// (threads < 1 counts as 1). After each item, on_done(d) is called with d = items finished so
// far, under a lock, in increasing order of d (a progress display needs nothing else).
void parallel_for(int count, int threads, const std::function<void(int)>& body,
                  const std::function<void(int)>& on_done = {});

}  // namespace lfm
