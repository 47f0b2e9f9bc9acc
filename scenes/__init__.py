"""Data only: scene files, sweep specs and dataset specs (``scenes/README.md`` documents every key).

This folder is importable as ``colorshift.scenes`` only so that it ships in the wheel as package data
(:func:`colorshift.scenes_dir` finds it, installed or in a checkout).
"""
