#include <gtest/gtest.h>
#include "orchestrator/estimator.hpp"
