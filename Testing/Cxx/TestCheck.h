// TestCheck.h: the CHECK macro of the C++ tests: report the failed
// condition with its location and make the test function return 1.
#ifndef TestCheck_h
#define TestCheck_h

#include <iostream>

#define CHECK(cond)                                                                                \
  do                                                                                               \
  {                                                                                                \
    if (!(cond))                                                                                   \
    {                                                                                              \
      std::cerr << __FILE__ << ":" << __LINE__ << ": check failed: " #cond << std::endl;           \
      return 1;                                                                                    \
    }                                                                                              \
  } while (0)

#endif
