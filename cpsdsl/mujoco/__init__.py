"""The MuJoCo backend (`--backend mujoco`, `pip install 'cpsdsl[mujoco]'`): the same scene, arm,
skills and perception as the PyBullet backend (`cpsdsl.sim`), with MuJoCo deciding the outcomes.

It shares with `sim` everything that is not the engine: the entities' URDF (`sim.scene.urdf`)
and spawn poses, the skills (`sim.skills`), the arm's motions (`sim.robot.Arm`), perception's
rules (`sim.perceive.Perceiving`) and the world's clock (`sim.world.Stepped`); what is MuJoCo's is
here: the compiled scene (`scene`), the arm's motors and IK (`arm`), the engine's readings
(`perceive`) and stepping, saving and restoring (`world`)."""
