"""``lr``: the basin table over a log grid of Adam rates.  The rate is *chosen on tuning seeds*
(:data:`docvo.study.seeds.TUNING_SEEDS` by default, never the demo's or the networks' seeds) by
the rule of :func:`docvo.study.presets.learning_rate.report.choose_learning_rate`, and every rate is
*reported on the held-out seeds* (the campaign's ``seeds``), with the chosen rate as the reference
of the paired comparisons.  ``cell``: the work of one (scene, seed) cell; ``report``: the choice and
the outputs from the cells."""
