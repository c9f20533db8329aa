"""qsn3d perception: a capture in, a scene (objects with category, centre, size and facing) out.

The lowest layer; it imports nothing from :mod:`kb` or :mod:`server` (tests/test_layers.py checks). The
data's path: :mod:`perception.capture` reads a capture (:mod:`perception.cloud_io`: PCD, PLY, depth
images; :mod:`perception.synth`: layouts rendered as a synthetic Kinect v1 frame) -> :mod:`perception.pipeline`
(:mod:`perception.floor`: the floor plane and the observer floor frame; :mod:`perception.clusters`: objects
standing on it; :mod:`perception.geometry`: each cluster's box and facing) -> :mod:`perception.classifier`
(:mod:`perception.features`: VFH, GRSD, shape and colour; an SVM) -> a scene in the format of
:mod:`kb.scene_format`. :mod:`perception.training` fits the classifier on labelled views;
:mod:`perception.ground_truth` renders random rooms with known ground truth for training and evaluation.

What the knowledge base adds (facts, narratives) and what needs both (describe, evaluate) lives in
:mod:`server` (:mod:`server.capture`, :mod:`server.evaluation`).
"""
