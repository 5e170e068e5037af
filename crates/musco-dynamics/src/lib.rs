//! Multibody and muscle dynamics for musco models.
