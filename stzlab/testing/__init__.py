"""Test helpers shipped with the package (as ``numpy.testing`` is part of numpy).

``synthetic``: stick-slip and slow-slip records with known truth (event times, drops,
classes) to test detector settings and fits on.
"""
