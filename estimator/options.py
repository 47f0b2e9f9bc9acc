"""The choice lists of the estimators' options, in one light module (no numpy) so that the CLI reads
them from here instead of repeating them, and ``colorshift --help`` stays instant."""

#: The methods behind :func:`colorshift.estimator.estimate`.
METHODS = ("thesis", "beer-lambert", "absolute")
#: The field's baselines (colorshift.estimator.baselines), known to estimate() but not run by default
#: in sweeps, whose committed references list METHODS.
BASELINES = ("constant", "red-channel", "udcp")
#: thesis: phi per channel as the appendix uses them, as Table 3 prints them, or from the prior.
THESIS_COEFFICIENTS = ("appendix", "table3", "corrected")
#: thesis: log(F/U)/(-phi) as the appendix computes it, or eq. 3.2's sign.
THESIS_SIGNS = ("appendix", "equation")
#: beer-lambert / absolute: the surface orientation assumed for the sun/sky balance.
NORMALS = ("auto", "camera-axis", "up")
#: absolute: from the optics alone, or from one known range.
ABSOLUTE_MODES = ("physics", "anchor")
