"""stzlab: a workbench for laboratory earthquakes.

Simulate the Shear-Transformation-Zone (STZ) friction model of Lieou et al. (2017, JGR)
under any loading history, read biaxial lab logs, detect slip events, fit models and
rebuild the paper's figures. SI units inside; lab units (MPa, µm, µm/s) at the edges.
"""

__version__ = "0.1.0"
