"""A run from request to outcome: planning (every input checked before anything is written), the
lifecycle that owns a run, stop signals, the run's recorded description (RunInfo), thread limits."""
