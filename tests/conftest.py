import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def _route_mujoco_warnings():
    """MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working directory (the
    repository's root under pytest): turn its warnings into Python warnings of the test instead."""
    try:
        import mujoco
    except ImportError:
        return
    import warnings
    mujoco.set_mju_user_warning(lambda text: warnings.warn(f"MuJoCo: {str(text).strip()}", RuntimeWarning))


_route_mujoco_warnings()
