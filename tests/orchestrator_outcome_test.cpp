#include <gtest/gtest.h>
#include "orchestrator/outcome.hpp"
