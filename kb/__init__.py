"""qsn3d kb: the knowledge base, a scene in (the format of :mod:`kb.scene_format`), qualitative facts,
narratives and answers out.

The Prolog modules (``*.pl``) hold the model of the paper; :mod:`kb.prolog` runs them in the embedded
SWI-Prolog, and :mod:`kb.api`, :mod:`kb.narrative`, :mod:`kb.query` and :mod:`kb.reasoning` are the Python
interface. It imports nothing from :mod:`perception` or :mod:`server` (tests/test_layers.py checks).
"""
