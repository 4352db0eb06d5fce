-- The paper's closed loop (RobotArm3 + RbfSmc, general disturbance, 20 s at 1 ms) wired through
-- OMSimulator's Lua API instead of an SSP file.
--
-- From the repository root, after `cargo run --release -p fmu-build -- build`:
--   OMSimulator examples/omsimulator/closed_loop.lua
-- FMU_DIR names another folder of built units; RESULT_FILE another result file.

local fmus = os.getenv("FMU_DIR") or "target/fmu"
local result = os.getenv("RESULT_FILE") or "closed_loop_oms.csv"

oms_setTempDirectory(os.getenv("OMS_TEMP") or "oms-temp")
oms_newModel("paper")
-- Weakly coupled: each unit steps on its own, values exchanged at communication points.
oms_addSystem("paper.loop", oms_system_wc)
oms_addSubModel("paper.loop.RobotArm3", fmus .. "/RobotArm3.fmu")
oms_addSubModel("paper.loop.RbfSmc", fmus .. "/RbfSmc.fmu")

for i = 1, 3 do
  local j = "[" .. i .. "]"
  oms_addConnection("paper.loop.RobotArm3.q" .. j, "paper.loop.RbfSmc.q" .. j)
  oms_addConnection("paper.loop.RobotArm3.dq" .. j, "paper.loop.RbfSmc.dq" .. j)
  oms_addConnection("paper.loop.RbfSmc.tau" .. j, "paper.loop.RobotArm3.tau" .. j)
end

-- Parameters are FMU variables; an enumeration is set by its item's value
-- (disturbance: 1 none, 2 general, 3 large; 0 custom uses alpha/beta).
oms_setInteger("paper.loop.RobotArm3.disturbance", 2)

oms_setFixedStepSize("paper.loop", 1e-3)
oms_setStartTime("paper", 0.0)
oms_setStopTime("paper", 20.0)
oms_setResultFile("paper", result)

oms_instantiate("paper")
oms_initialize("paper")
oms_simulate("paper")
oms_terminate("paper")
oms_delete("paper")
