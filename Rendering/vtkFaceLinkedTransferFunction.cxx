// vtkFaceLinkedTransferFunction.cxx: see the header.
#include "vtkFaceLinkedTransferFunction.h"

#include "vtkColorTransferFunction.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace
{

// Nodes of a function (x, values..., midpoint, sharpness) with a finite x
// and finite values; counts the others.
template <int Values>
struct Node
{
  double X, Y[Values], Mid, Sharp;
};

template <int Values, typename F>
std::vector<Node<Values>> FiniteNodes(F* f, int& dropped)
{
  std::vector<Node<Values>> nodes;
  double v[6];
  for (int i = 0; i < f->GetSize(); ++i)
  {
    f->GetNodeValue(i, v);
    Node<Values> n;
    n.X = v[0];
    bool finite = std::isfinite(v[0]);
    for (int k = 0; k < Values; ++k)
    {
      n.Y[k] = v[1 + k];
      finite = finite && std::isfinite(v[1 + k]);
    }
    n.Mid = v[1 + Values];
    n.Sharp = v[2 + Values];
    if (finite)
    {
      nodes.push_back(n);
    }
    else
    {
      ++dropped;
    }
  }
  // VTK sorts its nodes by x, which a NaN x leaves in no order.
  std::stable_sort(nodes.begin(), nodes.end(), [](const Node<Values>& a, const Node<Values>& b) { return a.X < b.X; });
  return nodes;
}

template <int Values>
bool Linear(const std::vector<Node<Values>>& nodes)
{
  return std::all_of(nodes.begin(), nodes.end(), [](const Node<Values>& n) { return n.Mid == 0.5 && n.Sharp == 0.0; });
}

} // namespace

facelinked::TransferFunction vtkFaceLinkedConvertTransferFunction(vtkVolumeProperty* prop, std::string* dropped)
{
  facelinked::TransferFunction tf;
  int droppedOpacity = 0, droppedColor = 0;
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  const std::vector<Node<1>> onodes = FiniteNodes<1>(opacity, droppedOpacity);
  const int n = 4096;
  if (Linear(onodes) || onodes.size() < 2 || droppedOpacity > 0)
  {
    // Node for node; a function with a dropped node is also taken linearly
    // (its table would be evaluated by VTK with the bad node in it).
    for (const Node<1>& o : onodes)
    {
      tf.OpacityX.push_back(o.X);
      tf.OpacityY.push_back(o.Y[0]);
    }
  }
  else
  {
    const double lo = onodes.front().X, hi = onodes.back().X;
    std::vector<double> table(n);
    opacity->GetTable(lo, hi, n, table.data());
    for (int i = 0; i < n; ++i)
    {
      tf.OpacityX.push_back(lo + (hi - lo) * i / (n - 1));
      tf.OpacityY.push_back(table[i]);
    }
  }
  tf.ClampOpacity = opacity->GetClamping() != 0;

  if (prop->GetColorChannels(0) == 1)
  {
    vtkPiecewiseFunction* gray = prop->GetGrayTransferFunction(0);
    tf.ClampColor = gray->GetClamping() != 0;
    const std::vector<Node<1>> nodes = FiniteNodes<1>(gray, droppedColor);
    for (const Node<1>& g : nodes)
    {
      tf.ColorX.push_back(g.X);
      tf.ColorY.emplace_back(g.Y[0]);
    }
    if (!Linear(nodes) && nodes.size() > 1 && droppedColor == 0)
    {
      tf.TableLo = nodes.front().X;
      tf.TableHi = nodes.back().X;
      std::vector<double> table(n);
      gray->GetTable(tf.TableLo, tf.TableHi, n, table.data());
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
    const std::vector<Node<3>> nodes = FiniteNodes<3>(color, droppedColor);
    for (const Node<3>& c : nodes)
    {
      tf.ColorX.push_back(c.X);
      tf.ColorY.emplace_back(c.Y[0], c.Y[1], c.Y[2]);
    }
    const bool linear = color->GetColorSpace() == VTK_CTF_RGB && Linear(nodes);
    if (!linear && nodes.size() > 1 && droppedColor == 0)
    {
      tf.TableLo = nodes.front().X;
      tf.TableHi = nodes.back().X;
      std::vector<double> table(3 * n);
      color->GetTable(tf.TableLo, tf.TableHi, n, table.data());
      for (int i = 0; i < n; ++i)
      {
        tf.ColorTable.emplace_back(table[3 * i], table[3 * i + 1], table[3 * i + 2]);
      }
    }
  }
  if (dropped)
  {
    for (const auto& [count, what] : { std::make_pair(droppedOpacity, "scalar opacity"),
           std::make_pair(droppedColor, "colour") })
    {
      if (count > 0)
      {
        *dropped += "the " + std::string(what) + " transfer function has " +
          std::to_string(count) + " node(s) at a non-finite scalar or with a non-finite value: " +
          "they are ignored. ";
      }
    }
  }
  tf.Finalize();
  return tf;
}
