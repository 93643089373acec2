// The one Catch2 main. The device under test comes from PROBEPLACE_DEVICE (see tests/fixture.hpp).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
