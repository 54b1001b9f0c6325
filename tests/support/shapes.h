#pragma once
// The analytic shapes (mesh/shapes.h) under the tests' names.
#include "mesh/shapes.h"

namespace arthro::test {

using mesh::box;
using mesh::cylinder;
using mesh::ellipsoid;
using mesh::sphere;
using mesh::torus;
using mesh::trough;

}  // namespace arthro::test
