"""The MJX arm: an 8-DOF arm picking and placing a cube, the paper's hierarchical controller, its
kinematic surrogate and Brax adapter (paper Sec. VIII)."""
