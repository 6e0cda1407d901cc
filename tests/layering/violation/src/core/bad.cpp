// Fixture for the layering check: core must not include io.
#include "magcal/io/csv_reader.h"
