#include "gelsight_driver/exit_status.h"

#include <atomic>

namespace gelsight_driver
{
namespace
{
std::atomic<bool> g_standalone{ false };
std::atomic<int> g_exit_status{ 0 };
}  // namespace

void setStandalone(bool standalone)
{
  g_standalone = standalone;
}

bool isStandalone()
{
  return g_standalone;
}

void reportFatal(int code)
{
  int expected = 0;
  g_exit_status.compare_exchange_strong(expected, code);
}

int exitStatus()
{
  return g_exit_status;
}

}  // namespace gelsight_driver
