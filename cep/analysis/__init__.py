"""What is made of runs: Table 1 beside the paper, convergence and ablation tables, the paper's figures."""
