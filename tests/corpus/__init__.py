"""The bad-input corpus of tests/test_bad_input_corpus.py and benchmarks/reliability_share.py.

base/       valid base inputs (tiny bridges, a scenario, a sweep, a case study, a road)
workspace   the workspace a case starts from, and the edits that break it
cases       the corpus: every hostile input, the command that reads it, what must be named
runner      a case in a forked copy of the process (time and memory limits) and the verdict
harness     preparing the corpus once, running a case, the share of clean errors
"""
