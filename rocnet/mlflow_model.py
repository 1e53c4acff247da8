"""The MLflow pyfunc of a registered RoCNet, logged as "model from code" (this file), so that
loading a registered model unpickles nothing: the weights are a checkpoint artifact read with
``torch.load(weights_only=True)``. MLflow executes this file when it loads the model.

    predict({"src": (N, 3), "tgt": (M, 3)}) -> {"transform": (4, 4), "matches": (K, 2),
                                                 "scores": (K,), "success": (1,),
                                                 "fitness": (1,), "inlier_rmse": (1,)}

``src`` and ``tgt`` may be float32 or float64 arrays or nested lists (the logged signature is
column-based, see ``rocnet.registry.signature``); a DataFrame of several rows is several pairs.
"""

import mlflow
import numpy as np
import pandas as pd

from rocnet.model import RoCNet
from rocnet.registration import register


class RoCNetPyfunc(mlflow.pyfunc.PythonModel):
    def load_context(self, context):
        self.model = RoCNet.from_checkpoint(context.artifacts["checkpoint"])
        # load_model(uri, model_config={"device": "cuda"}); default auto (CUDA when present)
        self.device = (context.model_config or {}).get("device", "auto")

    def predict(self, context, model_input, params=None):
        """One pair as a dict, or a DataFrame with one pair per row (what MLflow makes of a
        dict under the column signature) -> a dict, or a list of dicts for several rows."""
        if isinstance(model_input, dict):
            model_input = pd.DataFrame([model_input])
        if not isinstance(model_input, pd.DataFrame) or not {"src", "tgt"} <= set(model_input):
            raise ValueError("predict expects 'src' (N, 3) and 'tgt' (M, 3): a dict or rows")
        out = []
        for row in model_input.itertuples(index=False):
            result = register(
                _nested(row.src), _nested(row.tgt), self.model, device=self.device
            )  # register checks and converts both
            out.append(
                {
                    "transform": result.transform,
                    "matches": np.stack([result.src_indices, result.tgt_indices], 1),
                    "scores": result.scores,
                    "success": np.array([result.success]),
                    "fitness": np.array([result.fitness]),
                    "inlier_rmse": np.array([result.inlier_rmse]),
                }
            )
        return out[0] if len(out) == 1 else out


def _nested(cell):
    """A cell of the column signature: an (N, 3) array, or an array/list of N rows of 3."""
    if isinstance(cell, np.ndarray) and cell.dtype == object:
        return [list(r) for r in cell]
    return cell


mlflow.models.set_model(RoCNetPyfunc())
