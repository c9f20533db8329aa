"""qsn3d server: the application layer, the only one that composes perception and the knowledge base.

:mod:`server.capture` (a capture -> perception -> facts and narratives) and :mod:`server.evaluation`
(rendered scenes with ground truth -> perception -> the knowledge base's facts compared) use both
:mod:`perception` and :mod:`kb`; the command line (:mod:`server.cli` and its ``*_cli`` modules), the HTTP
service (:mod:`server.app`), the scene store (:mod:`server.store`) and the pictures (:mod:`server.render`)
sit on them. Nothing below imports from here (tests/test_layers.py checks).
"""
