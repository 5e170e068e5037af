//! Muscle-path wrapping over analytic surfaces, following OpenSim's
//! WrapCylinder, WrapEllipsoid and GeometryPath algorithms.
