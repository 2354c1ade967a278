/*
 * Private declarations of the library, one header per module (each with its
 * own include guard); this one includes them all, for the tests and
 * benchmarks that reach inside. The library's files include only what they
 * use.
 */
#ifndef CANOPY_IMPL_H
#define CANOPY_IMPL_H

#include "common.h"
#include "scene.h"
#include "geometry.h"
#include "material.h"
#include "pressure.h"
#include "meridian.h"
#include "newton.h"
#include "solution.h"
#include "solver_impl.h"
#include "bc.h"
#include "apex.h"
#include "shooting.h"
#include "continuation.h"
#include "results.h"
#include "march.h"

#endif /* CANOPY_IMPL_H */
