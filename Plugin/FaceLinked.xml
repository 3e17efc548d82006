<ServerManagerConfiguration>
  <!-- The Face-Linked Grid filter: vtkFaceLinkedGrid, its statistics as the
       output's field data (FaceLinked.Statistics, named components). -->
  <ProxyGroup name="filters">
    <SourceProxy name="FaceLinkedGrid" class="vtkFaceLinkedGrid" label="Face-Linked Grid">
      <Documentation long_help="Builds the face-linked structure of an unstructured grid."
                     short_help="Face-linked structure of polyhedral cells.">
        Builds the face-centred structure of Muigg, Hadwiger and Doleisch
        (per face a plane, front and back links, two flags and its vertices;
        no cells) and attaches it, with its statistics, to a shallow copy of
        the input as field data. No cell is tetrahedralized.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkUnstructuredGrid" />
        </DataTypeDomain>
        <Documentation>The unstructured grid (linear 3D cells and polyhedra).</Documentation>
      </InputProperty>
      <Hints>
        <ShowInMenu category="FaceLinked" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>

  <!-- The Face-Linked Volume representation. -->
  <ProxyGroup name="representations">
    <RepresentationProxy name="FaceLinkedVolumeRepresentation"
                         class="vtkFaceLinkedVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UnstructuredGridVolumeRepresentation">
      <Documentation>
        ParaView's unstructured-grid volume representation without its
        tetrahedralization, rendering with vtkFaceLinkedVolumeMapper.
      </Documentation>
      <!-- An unstructured grid, or a multiblock holding at least one (the
           OpenFOAM reader's internal mesh beside its boundary patches): the
           representation draws the union of the unstructured blocks. -->
      <InputProperty name="Input" command="SetInputConnection" override="1">
        <DataTypeDomain name="input_type" composite_data_supported="1">
          <DataType value="vtkUnstructuredGridBase" />
          <DataType value="vtkDataObjectTree" child_match="any">
            <DataType value="vtkUnstructuredGridBase" />
          </DataType>
        </DataTypeDomain>
        <InputArrayDomain attribute_type="cell" name="input_array_cell" optional="1" />
        <InputArrayDomain attribute_type="point" name="input_array_point" optional="1" />
      </InputProperty>
      <DoubleVectorProperty name="FaceLinkedSampleDistance"
                            label="Face-Linked Sample Distance"
                            command="SetSampleDistance"
                            number_of_elements="1"
                            default_values="0">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>
          Sampling step in world units, for Sampled integration and for Mean
          Value interpolation; 0 means 1/500 of the grid's diagonal. Cell
          scalars are integrated exactly and ignore it.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="FaceLinkedInterpolation"
                         label="Face-Linked Interpolation"
                         command="SetInterpolationMode"
                         number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Automatic" />
          <Entry value="1" text="Cell Constant" />
          <Entry value="2" text="Segment Linear" />
          <Entry value="3" text="Mean Value" />
        </EnumerationDomain>
        <Documentation>
          How the scalar varies inside a cell. Automatic: Cell Constant for
          cell data, Segment Linear for point data (values on the entry and
          exit faces, linear between). Mean Value: 3D mean value coordinates
          inside the cell, sampled (slower). A mode the array cannot serve
          falls back to Automatic with a warning.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="FaceLinkedIntegration"
                         label="Face-Linked Integration"
                         command="SetIntegrationMode"
                         number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Pre-Integrated" />
          <Entry value="1" text="Sampled" />
        </EnumerationDomain>
        <Documentation>
          Pre-Integrated: each linear piece exactly (partial pre-integration).
          Sampled: midpoint samples every sample distance.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="FaceLinkedMaximumCrossings"
                         label="Face-Linked Maximum Crossings"
                         command="SetMaximumNumberOfCrossings"
                         number_of_elements="1"
                         default_values="16384"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="16" />
        <Documentation>
          Bound on the cells one ray may cross; rays that need more are drawn
          magenta and counted.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="FaceLinkedAutoAdjustSampleDistances"
                         label="Face-Linked Interactive Subsampling"
                         command="SetAutoAdjustSampleDistances"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          While the view is dragged (ParaView's interactive renders ask for 5
          frames per second) cast one ray per few pixels, as many as the last
          frame's time allows, and fill the pixels between; still renders are
          full resolution. vtkUnstructuredGridVolumeRayCastMapper's
          AutoAdjustSampleDistances.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="FaceLinkedImageSampleDistance"
                            label="Face-Linked Image Sample Distance"
                            command="SetImageSampleDistance"
                            number_of_elements="1"
                            default_values="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0.1" max="100" />
        <Documentation>
          Pixels between rays (2: one ray per 2 x 2 pixels) in every render
          while Interactive Subsampling is off.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="FaceLinkedMaximumImageSampleDistance"
                            label="Face-Linked Maximum Image Sample Distance"
                            command="SetMaximumImageSampleDistance"
                            number_of_elements="1"
                            default_values="10"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0.1" max="100" />
        <Documentation>
          The coarsest Interactive Subsampling may go.
        </Documentation>
      </DoubleVectorProperty>
    </RepresentationProxy>

    <Extension name="UnstructuredGridRepresentation">
      <Documentation>
        Adds "Face-Linked Volume" to the representations of unstructured grids.
      </Documentation>
      <RepresentationType subproxy="FaceLinkedVolumeRepresentation" text="Face-Linked Volume" />
      <SubProxy>
        <Proxy name="FaceLinkedVolumeRepresentation"
               proxygroup="representations"
               proxyname="FaceLinkedVolumeRepresentation" />
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Face-Linked Volume">
            <Property name="FaceLinkedInterpolation" />
            <Property name="FaceLinkedIntegration" />
            <Property name="FaceLinkedSampleDistance" />
            <Property name="FaceLinkedMaximumCrossings" />
            <Property name="FaceLinkedAutoAdjustSampleDistances" />
            <Property name="FaceLinkedImageSampleDistance" />
            <Property name="FaceLinkedMaximumImageSampleDistance" />
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>

    <!-- A multiblock of an unstructured grid and polygonal blocks (the
         OpenFOAM reader with boundary patches selected) gets ParaView's
         GeometryRepresentation, which has no volume: offer Face-Linked
         Volume there too. The input domain above limits it to inputs with an
         unstructured block. The colour map comes from the surface, as for
         ParaView's own Volume. -->
    <Extension name="GeometryRepresentation">
      <Documentation>
        Adds "Face-Linked Volume" to multiblock inputs with an unstructured block.
      </Documentation>
      <RepresentationType subproxy="FaceLinkedVolumeRepresentation" text="Face-Linked Volume" />
      <SubProxy>
        <Proxy name="FaceLinkedVolumeRepresentation"
               proxygroup="representations"
               proxyname="FaceLinkedVolumeRepresentation" />
        <ShareProperties subproxy="SurfaceRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Face-Linked Volume">
            <Property name="ScalarOpacityFunction" />
            <Property name="ScalarOpacityUnitDistance" />
            <Property name="FaceLinkedInterpolation" />
            <Property name="FaceLinkedIntegration" />
            <Property name="FaceLinkedSampleDistance" />
            <Property name="FaceLinkedMaximumCrossings" />
            <Property name="FaceLinkedAutoAdjustSampleDistances" />
            <Property name="FaceLinkedImageSampleDistance" />
            <Property name="FaceLinkedMaximumImageSampleDistance" />
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
