"""docvo's property suite for any pair method, run with pytest:

    pytest --pyargs docvo.testing.method_suite --docvo-method examples/lbfgs_alignment.py:LBFGSAlignment

Each test draws rendered street problems (:func:`docvo.testing.rendered.rendered_pairs`) and checks
one property of :mod:`docvo.testing.method_properties`; a failure prints the drawn problem (scene,
seed, frame, perturbation).  ``DOCVO_SUITE_EXAMPLES`` sets the examples per property (default 6).
"""
