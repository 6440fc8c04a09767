# The paper's pursuers: patrol at their own speed, deflected by the walls; chase at Vp_max straight at the evader
# while it is within R_p; resume patrol when it is lost.
_target_: cep.sim.pursuit.PaperPursuit
