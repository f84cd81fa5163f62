"""Steps real MuJoCo for `physics::mujoco::MujocoSim` (`morphogen replay-mujoco`).

Protocol: one JSON object per line on stdin, one reply per line on stdout.

  {"cmd": "load", "xml": MJCF, "root_body": ID, "frame_skip": K, "control_dt": DT,
   "alive_bonus": A, "ctrl_cost_weight": W}
      -> {"ok": true, "mujoco": VERSION, "nq": .., "nv": .., "nu": ..}
  {"cmd": "reset"}                           starts a new episode (MuJoCo's qpos0, zero qvel)
      -> {"ok": true}
  {"cmd": "set_state", "qpos": [..], "qvel": [..]}
      -> {"ok": true}                        (before the episode's first step it also sets
                                              the episode's start position)
  {"cmd": "step", "ctrl": [..]}              one mj_step with these controls
      -> {"qpos": [..], "qvel": [..], "time": t}
  {"cmd": "episodes"}
      -> {"episodes": [{"return": R, "distance": D, "steps": N}, ...]}
  {"cmd": "quit"}

The driver computes each episode's return itself, from MuJoCo's state and the task's reward
terms (docs/tasks.md): every `frame_skip` steps (one control step) it adds
(x_after - x_before) / control_dt of the root body, the alive bonus, and
ctrl_cost_weight * mean(ctrl^2); the distance is the root body's horizontal distance from
its position at the episode start. Errors are replied as {"error": MESSAGE}.
"""
import json
import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "disable")
import mujoco  # noqa: E402


class Episode:
    def __init__(self):
        self.ret = 0.0
        self.steps = 0
        self.start = None
        self.distance = 0.0

    def summary(self):
        return {"return": self.ret, "distance": self.distance, "steps": self.steps}


class Driver:
    def __init__(self):
        self.m = None
        self.d = None
        self.episodes = []
        self.physics_steps = 0
        self.x_before = 0.0

    def root(self):
        mujoco.mj_kinematics(self.m, self.d)
        return self.d.xpos[self.root_id]

    def load(self, msg):
        self.m = mujoco.MjModel.from_xml_string(msg["xml"])
        self.d = mujoco.MjData(self.m)
        self.root_id = int(msg["root_body"])
        if not 0 < self.root_id < self.m.nbody:
            raise ValueError(f"root body {self.root_id} is not a body of the model")
        self.frame_skip = int(msg["frame_skip"])
        self.control_dt = float(msg["control_dt"])
        self.alive = float(msg["alive_bonus"])
        self.ctrl_weight = float(msg["ctrl_cost_weight"])
        return {"ok": True, "mujoco": mujoco.__version__, "nq": self.m.nq, "nv": self.m.nv,
                "nu": self.m.nu}

    def reset(self, _msg):
        mujoco.mj_resetData(self.m, self.d)
        self.episodes.append(Episode())
        self.physics_steps = 0
        return {"ok": True}

    def set_state(self, msg):
        self.d.qpos[:] = msg["qpos"]
        self.d.qvel[:] = msg["qvel"]
        mujoco.mj_forward(self.m, self.d)
        if self.episodes and self.episodes[-1].steps == 0 and self.physics_steps == 0:
            self.episodes[-1].start = self.root()[:2].copy()
        return {"ok": True}

    def step(self, msg):
        ctrl = msg["ctrl"]
        if self.physics_steps % self.frame_skip == 0:
            self.x_before = float(self.root()[0])
        self.d.ctrl[:] = ctrl
        mujoco.mj_step(self.m, self.d)
        self.physics_steps += 1
        if self.physics_steps % self.frame_skip == 0 and self.episodes:
            ep = self.episodes[-1]
            pos = self.root()
            cost = self.ctrl_weight * sum(u * u for u in ctrl) / len(ctrl) if ctrl else 0.0
            ep.ret += (pos[0] - self.x_before) / self.control_dt + self.alive - cost
            ep.steps += 1
            if ep.start is not None:
                ep.distance = math.hypot(pos[0] - ep.start[0], pos[1] - ep.start[1])
        return {"qpos": self.d.qpos.tolist(), "qvel": self.d.qvel.tolist(), "time": self.d.time}

    def summary(self, _msg):
        return {"episodes": [e.summary() for e in self.episodes]}


def main():
    driver = Driver()
    handlers = {"load": driver.load, "reset": driver.reset, "set_state": driver.set_state,
                "step": driver.step, "episodes": driver.summary}
    for line in sys.stdin:
        try:
            msg = json.loads(line)
            cmd = msg.get("cmd")
            if cmd == "quit":
                break
            if cmd not in handlers:
                raise ValueError(f"unknown command {cmd!r}")
            if cmd != "load" and driver.m is None:
                raise ValueError("no model loaded (send load first)")
            reply = handlers[cmd](msg)
        except Exception as e:  # every failure is a reply, the Rust side reports it
            reply = {"error": f"{type(e).__name__}: {e}"}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
