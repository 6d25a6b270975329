// The Catch2 test runner's entry point; the tests live in test_<kernel>.cpp beside it.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
