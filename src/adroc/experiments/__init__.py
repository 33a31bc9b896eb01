"""Experiments: the paper's protocols, trial rules, a parallel resumable runner, tables, figures."""
