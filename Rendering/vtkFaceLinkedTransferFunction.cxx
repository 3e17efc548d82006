// vtkFaceLinkedTransferFunction.cxx: see the header.
#include "vtkFaceLinkedTransferFunction.h"

#include "vtkColorTransferFunction.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"

#include <vector>

facelinked::TransferFunction vtkFaceLinkedConvertTransferFunction(vtkVolumeProperty* prop)
{
  facelinked::TransferFunction tf;
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  bool opacityLinear = true;
  double node[6];
  for (int i = 0; i < opacity->GetSize(); ++i)
  {
    opacity->GetNodeValue(i, node);
    opacityLinear = opacityLinear && node[2] == 0.5 && node[3] == 0.0;
  }
  if (opacityLinear)
  {
    for (int i = 0; i < opacity->GetSize(); ++i)
    {
      opacity->GetNodeValue(i, node);
      tf.OpacityX.push_back(node[0]);
      tf.OpacityY.push_back(node[1]);
    }
  }
  else
  {
    double range[2];
    opacity->GetRange(range);
    const int n = 4096;
    std::vector<double> table(n);
    opacity->GetTable(range[0], range[1], n, table.data());
    for (int i = 0; i < n; ++i)
    {
      tf.OpacityX.push_back(range[0] + (range[1] - range[0]) * i / (n - 1));
      tf.OpacityY.push_back(table[i]);
    }
  }

  tf.ClampOpacity = opacity->GetClamping() != 0;
  if (prop->GetColorChannels(0) == 1)
  {
    vtkPiecewiseFunction* gray = prop->GetGrayTransferFunction(0);
    tf.ClampColor = gray->GetClamping() != 0;
    bool linear = true;
    for (int i = 0; i < gray->GetSize(); ++i)
    {
      gray->GetNodeValue(i, node);
      linear = linear && node[2] == 0.5 && node[3] == 0.0;
      tf.ColorX.push_back(node[0]);
      tf.ColorY.emplace_back(node[1]);
    }
    if (!linear && gray->GetSize() > 1)
    {
      const int n = 4096;
      double range[2];
      gray->GetRange(range);
      std::vector<double> table(n);
      gray->GetTable(range[0], range[1], n, table.data());
      tf.TableLo = range[0];
      tf.TableHi = range[1];
      for (int i = 0; i < n; ++i)
      {
        tf.ColorTable.emplace_back(table[i]);
      }
    }
  }
  else
  {
    vtkColorTransferFunction* color = prop->GetRGBTransferFunction(0);
    tf.ClampColor = color->GetClamping() != 0;
    bool linear = color->GetColorSpace() == VTK_CTF_RGB;
    for (int i = 0; i < color->GetSize(); ++i)
    {
      color->GetNodeValue(i, node);
      linear = linear && node[4] == 0.5 && node[5] == 0.0;
    }
    for (int i = 0; i < color->GetSize(); ++i)
    {
      color->GetNodeValue(i, node);
      tf.ColorX.push_back(node[0]);
      tf.ColorY.emplace_back(node[1], node[2], node[3]);
    }
    if (!linear && color->GetSize() > 1)
    {
      const int n = 4096;
      double range[2];
      color->GetRange(range);
      std::vector<double> table(3 * n);
      color->GetTable(range[0], range[1], n, table.data());
      tf.TableLo = range[0];
      tf.TableHi = range[1];
      for (int i = 0; i < n; ++i)
      {
        tf.ColorTable.emplace_back(table[3 * i], table[3 * i + 1], table[3 * i + 2]);
      }
    }
  }
  tf.Finalize();
  return tf;
}

