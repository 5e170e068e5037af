"""Model-editing tools that write OpenSim ``.osim`` files."""

from .foot_contact import FootContactParameters, add_foot_contact, default_foot_spheres

__all__ = ["FootContactParameters", "add_foot_contact", "default_foot_spheres"]
