def gait_metrics(t): raise NotImplementedError
