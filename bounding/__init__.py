"""bounding: periodic gaits of a quadruped with a flexible spine (Kamimura et al. 2018).

The runtime uses only the CasADi functions in generated/ (emitted by derive/), never SymPy.
"""
