#pragma once
// Splitting an index range over the machine's cores.
#include <cstddef>
#include <functional>

namespace arthro {

/// Calls `body(begin, end)` on disjoint chunks covering [0, n), on up to `threads` threads
/// (0: one per core). Each index belongs to exactly one chunk, so a body that writes only its
/// own indices gives the same result whatever the thread count. The first exception thrown by
/// a body is rethrown here after all threads have stopped.
void parallel_for(std::size_t n, const std::function<void(std::size_t begin, std::size_t end)>& body, unsigned threads = 0);

/// Calls `task(i)` for every i in [0, n) on up to `threads` threads (0: one per core), handing
/// out indices one at a time: for a few expensive, uneven tasks (batch rows, simulations) that
/// parallel_for's chunking would leave on one thread. A task that writes only its own outputs
/// gives the same result whatever the thread count. The first exception is rethrown here after
/// all threads have stopped; tasks not yet started are skipped once one has thrown.
void parallel_tasks(std::size_t n, const std::function<void(std::size_t i)>& task, unsigned threads = 0);

}  // namespace arthro
