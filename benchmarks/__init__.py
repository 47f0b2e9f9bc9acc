"""The benchmarks (``colorshift bench`` / ``make bench``): speed and accuracy figures, each against a
baseline measured in the same run. Not part of the installed package."""
