"""Development-time derivation layer: SymPy forms -> CasADi functions -> C in generated/.

Run ``python -m derive`` (or ``make derive``) to regenerate generated/ deterministically.
The runtime package (taperarm) never imports this package or SymPy.
"""
