#include <gtest/gtest.h>
#include "engine/engine.hpp"
using namespace wetsweep;
TEST(Smoke, Builds) { SUCCEED(); }
