"""Studies: a YAML grid expanded into trials, the claims they judge, and the executors that run them."""
