from .shear_walls import ShearWalls

__all__ = ["ShearWalls"]
