#include "orchestrator/outcome.hpp"
