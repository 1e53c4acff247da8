"""The MLflow pyfunc of a registered RoCNet, logged as "model from code" (this file), so that
loading a registered model unpickles nothing: the weights are a checkpoint artifact read with
``torch.load(weights_only=True)``. MLflow executes this file when it loads the model.

    predict({"src": (N, 3), "tgt": (M, 3)}) -> {"transform": (4, 4), "matches": (K, 2),
                                                 "scores": (K,), "success": (1,)}
"""

import mlflow
import numpy as np


class RoCNetPyfunc(mlflow.pyfunc.PythonModel):
    def load_context(self, context):
        from rocnet.model import RoCNet

        self.model = RoCNet.from_checkpoint(context.artifacts["checkpoint"])

    def predict(self, context, model_input, params=None):
        from rocnet.registration import register

        if not isinstance(model_input, dict) or not {"src", "tgt"} <= set(model_input):
            raise ValueError("predict expects a dict with 'src' (N, 3) and 'tgt' (M, 3)")
        result = register(model_input["src"], model_input["tgt"], self.model)
        return {
            "transform": result.transform,
            "matches": np.stack([result.src_indices, result.tgt_indices], 1),
            "scores": result.scores,
            "success": np.array([result.success]),
        }


mlflow.models.set_model(RoCNetPyfunc())
