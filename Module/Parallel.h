// Parallel.h: the core's one parallel loop. The core has no VTK, so it
// cannot use vtkSMPTools; this splits a range into one contiguous chunk per
// hardware thread (std::thread). Chunks are contiguous and ordered, so a
// caller that keeps per-chunk results and joins them in chunk order gets
// the same answer as a serial loop, whatever the thread count.
#ifndef FaceLinkedParallel_h
#define FaceLinkedParallel_h

#include <algorithm>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

namespace facelinked
{

/// Threads the core uses: the hardware's, at least 1 and at most 64.
inline int NumberOfThreads()
{
  const unsigned n = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(n, 1u, 64u));
}

/// Calls body(chunk, begin, end) for NumberOfChunks(n) contiguous chunks
/// covering [0, n), in parallel. Ranges below `grain` run on the calling
/// thread as one chunk. An exception in a chunk is rethrown here.
template <typename Body>
void ParallelChunks(std::int64_t n, int chunks, Body&& body)
{
  if (chunks <= 1 || n <= 1)
  {
    body(0, std::int64_t(0), n);
    return;
  }
  std::vector<std::thread> threads;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(chunks));
  threads.reserve(static_cast<std::size_t>(chunks - 1));
  auto run = [&](int k)
  {
    try
    {
      body(k, n * k / chunks, n * (k + 1) / chunks);
    }
    catch (...)
    {
      errors[static_cast<std::size_t>(k)] = std::current_exception();
    }
  };
  for (int k = 1; k < chunks; ++k)
  {
    threads.emplace_back(run, k);
  }
  run(0);
  for (auto& t : threads)
  {
    t.join();
  }
  for (auto& e : errors)
  {
    if (e)
    {
      std::rethrow_exception(e);
    }
  }
}

/// The chunk count for a range of n items: one per thread, or 1 below grain.
inline int NumberOfChunks(std::int64_t n, std::int64_t grain = 4096)
{
  return n < grain ? 1 : NumberOfThreads();
}

} // namespace facelinked

#endif
