"""The report: what reads rows. Tables, intervals, versus, figures, ablation and study plans,
robustness and the paper's tables. It imports neither the simulator nor torch (a layout test
says so), so `table` and its kin start fast and run where PyBullet is not installed."""
