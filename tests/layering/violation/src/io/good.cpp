// Fixture for the layering check: io may include core.
#include "magcal/core/error.h"
