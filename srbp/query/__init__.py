"""Retrieval and classification of new captures against a study's results.

* :mod:`srbp.query.model`: classifiers trained on every labelled sequence, persisted as data
  (JSON + NumPy arrays, digests checked on load; nothing pickled);
* :mod:`srbp.query.search`: exact top-k DTW search with lower bounds and early abandoning;
* :mod:`srbp.query.engine`: the library loaded once, one capture answered at a time;
* :mod:`srbp.query.unknown`: the library's nearest-neighbour distances, calibrated
  probabilities and the ``unknown`` answer;
* :mod:`srbp.query.retarget`: a capture's bone lengths set to the library's mean skeleton;
* :mod:`srbp.query.answers`: a list of captures answered, printed, written and drawn;
* :mod:`srbp.query.command`: ``srbp query`` (captures in, neighbours and prediction out);
* :mod:`srbp.query.training`: training a model from a spec and writing it;
* :mod:`srbp.query.model_command`: ``srbp model`` (its options).
"""
