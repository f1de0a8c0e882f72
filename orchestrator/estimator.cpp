#include "orchestrator/estimator.hpp"
