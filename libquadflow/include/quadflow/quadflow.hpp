// quadflow: adaptive quadtree flow library. One include for all of it.
#pragma once

#include "quadflow/version.hpp"

#include "quadflow/adapt/wavelet.hpp"
#include "quadflow/bc/boundary.hpp"
#include "quadflow/field/intergrid.hpp"
#include "quadflow/io/snapshot.hpp"
#include "quadflow/io/state.hpp"
#include "quadflow/ns/advection.hpp"
#include "quadflow/ns/navier_stokes.hpp"
#include "quadflow/ns/projection.hpp"
#include "quadflow/solvers/coarse.hpp"
#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/solvers/galerkin.hpp"
#include "quadflow/solvers/krylov.hpp"
#include "quadflow/solvers/multigrid.hpp"
#include "quadflow/solvers/poisson.hpp"
#include "quadflow/solvers/viscosity.hpp"
#include "quadflow/tree/iterate.hpp"
#include "quadflow/tree/key.hpp"
#include "quadflow/tree/topology.hpp"
#include "quadflow/tree/tree.hpp"
