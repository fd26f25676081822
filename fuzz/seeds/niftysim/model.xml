<?xml version="1.0"?>
<Model>
<!-- seed -->
<SystemParams><TimeStep>1e-5</TimeStep><TotalTime>1</TotalTime><DampingCoeff>0.065</DampingCoeff><Density>1e-6</Density><DoDeformableCollision>0</DoDeformableCollision><HGKappa> 0.075 </HGKappa></SystemParams>
<Nodes DOF="3" NumNodes="5">
 0 0 0
 1 0 0
 0 1 0
 0 0 1
 1 1 1
</Nodes>
<Elements Type="T4" NumEls="2">
0 1 2 3
4 1 3 2
</Elements>
<ElementSet Size="1">0<Material Type="NH"><ElasticParams NumParams="2">1.5 750</ElasticParams></Material></ElementSet><ElementSet Size="1"><Material Type="LE"><ElasticParams NumParams="2">3 0.49</ElasticParams><Density>2e-6</Density></Material>
1
</ElementSet>
<Constraint DOF="2" Type="Fix" NumNodes="2"><Nodes>0 3</Nodes></Constraint>
<Constraint DOF="0" LoadShape="RAMP" NumNodes="3" Type="Disp"><Nodes>0
2
3</Nodes><Magnitudes Type="UNIFORM">0.3</Magnitudes></Constraint>
<Constraint LoadShape="RAMP" NumNodes="all" Type="Gravity"><Nodes>0</Nodes><AccelerationMagnitude>4905.0</AccelerationMagnitude><AccelerationDirection>0 2 0</AccelerationDirection></Constraint>
<Constraint Type="Pressure" NumFaces="1" FaceType="Tri" LoadShape="RAMP"><Faces>0 1 2</Faces><Magnitude>1</Magnitude></Constraint>
<ContactPlate><a>-10 2 -10</a><b>10 2 -10</b><c>-10 2 10</c><Disp>0 -0.5 0</Disp><SlvNodes NumNodes="5">0 1 2 3 4</SlvNodes></ContactPlate>
<Output Freq="100"><Variable>U</Variable></Output>
</Model>
